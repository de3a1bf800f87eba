// The operator's commands on the socket (README, `armd ctl`): one request line in, one
// reply line out. Runs in the supervisor, never in the control thread.
#pragma once

#include <string>

#include "armd/runtime/config.hpp"
#include "armd/runtime/control_cycle.hpp"
#include "armd/runtime/records.hpp"
#include "armd/runtime/spsc_queue.hpp"

namespace armd {

// Answers `line` (status, hold, retrain, estimate, save-params, stop). `status` is the
// latest status record of the control thread, if `have_status`; the other commands are
// queued for the control thread.
// `last_save` (may be null) is the logger's account of the last save-params, reported
// by status as last_save: {ok, t_s, age_s, error}.
struct SaveReport {
  bool any = false;
  bool ok = false;
  double t_s = 0.0;
  double age_s = 0.0;
  std::string error;
};
std::string handleOperatorCommand(const std::string& line, const Config& cfg, const ControlCycle& cycle,
                                  SpscQueue<OperatorCommand>& commands, const StatusRecord& status,
                                  bool have_status, const SaveReport* last_save = nullptr);

}  // namespace armd
