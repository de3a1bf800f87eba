// The operator's commands on the socket (README, `armd ctl`): one request line in, one
// reply line out. Runs in the supervisor, never in the control thread.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "armd/runtime/config.hpp"
#include "armd/runtime/mode_machine.hpp"
#include "armd/runtime/latency_bins.hpp"
#include "armd/runtime/records.hpp"
#include "armd/runtime/spsc_queue.hpp"

namespace armd {

// Answers `line` (status, hold, retrain, estimate, save-params, stop). `status` reports
// the supervisor's LiveStatus; the other commands are queued for the control thread.
// The save report is the logger's account of the last save-params, reported by status as
// last_save: {ok, t_s, age_s, error}.
struct SaveReport {
  bool any = false;
  bool ok = false;
  double t_s = 0.0;
  double age_s = 0.0;
  std::string error;
};

// What the supervisor knows of the run (issue 21): the control thread's latest status
// record, the wake-up latencies of every cycle so far (summed from the records' bins) and
// the logger's last save. `status` replies with it, and the `watch` stream publishes it.
struct LiveStatus {
  StatusRecord latest{};
  bool have_status = false;
  LatencyTally wakeup;
  std::uint64_t records = 0;
  SaveReport save;

  void add(const StatusRecord& s) {
    latest = s;
    have_status = true;
    wakeup.add(s.wakeup_bins, s.wakeup_window_max_us);
    ++records;
  }
};

// The status as one JSON object (one line), as `status` and the watch stream send it.
std::string statusJson(const Config& cfg, const LiveStatus& live);

// Sends one command to the control thread and waits, bounded, for the mode machine's
// verdict (RealtimeRun's; nothing when no reply came in time or the run is ending).
using SendCommand = std::function<std::optional<CommandReply>(OperatorCommand)>;

// Answers `line` (status, hold, retrain, estimate, save-params, stop, recover). `status`
// reports the supervisor's LiveStatus; every other command goes to the control thread,
// whose mode machine admits or refuses it (mode_machine.hpp): the reply is its verdict and
// reason, never a guess from a status record that may be 100 ms old.
std::string handleOperatorCommand(const std::string& line, const Config& cfg, const SendCommand& send,
                                  const LiveStatus& live);

}  // namespace armd
