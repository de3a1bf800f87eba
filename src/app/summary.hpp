// summary.json (SPEC 13) and the closing log lines of a run.
#pragma once

#include <cstdint>
#include <string>

#include "armd/runtime/config.hpp"
#include "armd/runtime/control_cycle.hpp"
#include "armd/runtime/plan_report.hpp"
#include "backends.hpp"
#include "log_drain.hpp"
#include "run_loops.hpp"

namespace armd {

struct RunSummaryInputs {
  const Config& cfg;
  const PlanReport& plan;
  const PlantTruth* truth;          // nullptr on the rig
  const char* backend_name;
  const ControlCycle& cycle;
  const LogDrain& logs;
  std::uint64_t queue_rows_dropped;
  const RunOutcome& outcome;
  int exit_code;
  const std::string& exit_reason;
  double wall_s;
  const VirtualClockRun* virtual_run;  // exactly one of these two
  const RealtimeRun* realtime_run;
  const std::string& output_failures;  // "" or what could not be written after motion began
};

// "completed", "safety_stop", ... as summary.json says it.
const char* statusReason(CycleStatus s);

// The cycle's fault in words: what, which joint, errno.
std::string faultText(const CycleStats& st);

// The text of summary.json.
std::string summaryJson(const RunSummaryInputs& in);

// The run's result in the log: parameters, friction, force estimate.
void logRunResult(const RunSummaryInputs& in);

}  // namespace armd
