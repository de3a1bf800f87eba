// Two operator tools on the rig, outside the control loop (docs/rig.md):
//
//   armd zero   every analogue output of the board to 0 V and the heartbeat line low, then
//               exit: for the operator, and for ExecStopPost= in tools/armd.service (after
//               a crash, an OOM kill or a SIGKILL the DAC keeps its last code).
//   armd probe  with the drives OFF: configures the counters as a run does, keeps the
//               outputs at 0 V, and reads the counters and the up/down lines while the
//               operator turns each joint by hand; says whether the direction and the
//               counts per radian are plausible.
#pragma once

#include <string>
#include <vector>

#include "comedi/comedi_settings.hpp"
#include "comedi/system_calls.hpp"

namespace armd::comedi {

// Checks the board's identity (driver and board name), then writes 0 V (nominal
// conversion: code of 0 V in range 0) to every channel of every AO subdevice, and the
// heartbeat line low when one is configured. False with a message naming the device
// (a running armd holds the AO lock: EBUSY/EACCES). `lines` says what was written.
bool zeroAllOutputs(const ComediSettings& settings, std::vector<std::string>* lines, std::string* error);

struct ProbeSettings {
  double duration_s = 30.0;     // how long the operator has
  double sweep_deg = 90.0;      // the operator turns each joint about this far in +q, and back
  double sample_period_s = 0.002;
  double rad_per_count[kJoints] = {0.0, 0.0};  // the configured conversion (arm.*)
};

// What the probe saw of one joint.
struct JointProbeResult {
  std::int64_t min_count = 0, max_count = 0;  // relative to the first reading
  std::int64_t first_move = 0;                // sign of the first movement beyond 5 % of the sweep
  std::uint64_t rising_samples = 0, falling_samples = 0;
  std::uint64_t rising_with_line_high = 0, falling_with_line_high = 0;
  bool line_seen_low = false, line_seen_high = false;
  bool moved = false, direction_ok = false, scale_ok = false;
  double excursion_deg = 0.0;               // (max - min) through the configured counts per radian
  double counts_per_rad_measured = 0.0;     // (max - min) / sweep, if the sweep was made as asked
  std::vector<std::string> verdict;         // plain sentences
};

// Runs the probe (opening the DAQ as a run does, JR3 left closed). `progress` (optional)
// is called about twice a second with a status line; `stop` (optional) ends it early.
// False with a message on a hardware error; otherwise fills `results`.
bool probeJoints(const ComediSettings& settings, const ProbeSettings& probe, const SystemCalls& sys,
                 JointProbeResult results[kJoints], void (*progress)(const std::string& line),
                 bool (*stop)(), std::string* error);

}  // namespace armd::comedi
