// Settings of the rig's hardware backends (hal.comedi and hal.jr3 in the configuration;
// schema and wiring in docs/rig.md). Plain structs, filled from YAML by
// readComediSettings() before anything is opened.
//
// Defaults are the old rig on a PCI-6025E as the ni_pcimio driver lays it out since 2007
// (hardware_api.md section 3): counters on subdevices 11 (GPCT0) and 12 (GPCT1), AI on 0,
// AO on 1. The old lab code's channel map, with armd's joint 1 = pitch, joint 2 = roll:
//   pitch: counter GPCT1 (clock PFI3), current monitor AI 2, command AO 1
//   roll:  counter GPCT0 (clock PFI8), current monitor AI 1, command AO 0
#pragma once

#include <cstdint>
#include <string>

#include "armd/core/fts_processing.hpp"
#include "armd/core/types.hpp"
#include "armd/runtime/config.hpp"
#include "armd/runtime/yaml_reader.hpp"

namespace armd::comedi {

enum class AnalogReference { kGround, kCommon, kDiff, kOther };  // comedi AREF_*

// One analog channel. The range is chosen by comedi_find_range() as the smallest
// bipolar range of the channel that holds +-range_v.
struct AnalogChannel {
  int subdevice = 0;
  int channel = 0;
  double range_v = 5.0;
  AnalogReference aref = AnalogReference::kGround;
};

// An NI general-purpose counter (ni_tio) fed by an LS7184: clock pulses on a PFI line,
// direction on the counter's dedicated UP_DOWN pin. Channel 0 (the count) is used.
struct CounterChannel {
  int subdevice = 11;
  int clock_pfi = 8;                // PFI line wired to the LS7184 CLK output (checked against the board's PFI count)
  int up_down_dio = 6;              // DIO line (subdevice dio_subdevice) shared with this counter's UP_DOWN pin:
                                    // read by `armd probe` only (GPCTR0_UP_DOWN = DIO6, GPCTR1_UP_DOWN = DIO7)
  bool count_falling_edge = true;   // the CLK pulses are active low (thesis Appendix A.2)
  std::uint32_t initial_count = 0;  // written while disarmed, before arming
};

struct JointIo {
  CounterChannel counter;
  AnalogChannel monitor;  // motor-current monitor of the drive (AI)
  AnalogChannel command;  // current command to the drive (AO)
};

enum class Calibration {
  kAuto,      // use the board's calibration file if there is one, else nominal conversion
  kRequired,  // fail if there is no calibration file for the board
  kOff,       // nominal linear conversion from range and maxdata
};

// An optional heartbeat: one DIO line toggled by every cycle's instruction list, for an
// external watchdog (a retriggerable monostable) that holds the drives' enable while the
// line keeps toggling (docs/rig.md, "Fail-safe").
struct HeartbeatLine {
  bool enabled = false;
  int subdevice = 2;  // the 6025E's DIO subdevice
  int channel = 0;
};

struct DaqSettings {
  std::string device = "/dev/comedi0";
  // The board armd expects behind `device` (comedi minors follow attach order): a different
  // driver or board is a hardware error naming both.
  std::string driver = "ni_pcimio";
  std::string board = "pci-6025e";
  int pfi_subdevice = 7;  // the PFI lines (NI_PFI_DIO_SUBDEV): their count bounds clock_pfi
  int dio_subdevice = 2;  // the DIO port carrying the up/down lines (probe)
  HeartbeatLine heartbeat;
  JointIo joint[kJoints];
  int ai_settle_ns = 10000;  // mux settling before each AI conversion (INSN_WAIT, < 100 us); 0 = none
  Calibration calibration = Calibration::kAuto;
  std::string calibration_file;  // "" = comedilib's default path for the board
  // From the rest of the configuration:
  int counter_bits = 24;                        // arm.counter_bits; must match the counter's maxdata
  double output_limit_v[kJoints] = {5.0, 5.0};  // arm.output_limit_v; AO writes never exceed it
  double rate_hz = 3000.0;                      // run.rate_hz
};

enum class Jr3Driver {
  kComedi,  // mainline jr3_pci: one AI subdevice per sensor, channel = filter * 8 + axis
  kIoctl,   // Mario Prats's jr3pci-linux: /dev/jr3, one ioctl per filter block
};

// How jr3pci-linux numbers its ioctls (hardware_api.md 4b). Both put per sensor
// RESET, FILTER0..6, ZEROOFFS, GET_FULL_SCALES in this order; they differ in the stride.
enum class Jr3IoctlNumbering {
  kPratsV03,  // Prats v0.3 (and the fork before 2017): 10 numbers per sensor
  kUc3m2017,  // roboticslab-uc3m fork since 2017 ("breaks bw compat"): 11 per sensor (SET_FULL_SCALES)
};

enum class Jr3Tare {
  kSoftware,  // armd averages tare_samples readings before the run
  kDriver,    // jr3pci-linux ZEROOFFS (ioctl driver only)
  kOff,
};

struct Jr3Settings {
  bool enabled = false;  // fts.enabled
  Jr3Driver driver = Jr3Driver::kComedi;
  std::string device = "/dev/comedi1";
  int sensor = 0;  // comedi subdevice / jr3pci sensor index
  int filter = 1;  // 0 = unfiltered, 1..6 = cascaded low-pass, each 1/4 of the previous
  Jr3IoctlNumbering ioctl_numbering = Jr3IoctlNumbering::kPratsV03;
  // Sensor units -> SI. comedi: the range of a channel is the full scale in kN (forces) and
  // kN m (moments, for a sensor whose moment unit is dN m), so 1000 both. ioctl: full scales
  // are in the sensor's own units, N and dN m for a metric sensor, so 1 and 0.1.
  double force_scale_n_per_unit = 1000.0;
  double moment_scale_nm_per_unit = 1000.0;
  Jr3Tare tare = Jr3Tare::kSoftware;
  int tare_samples = 500;
  double tare_interval_s = 0.002;
  double startup_timeout_s = 30.0;  // jr3_pci answers EAGAIN until its DSP is initialised
  // What the SPEC 7 chain expects the sensor to read at the home pose with no contact
  // (plate compression and tool weight, sensor frame): the tare keeps it in the reading
  // so that fts.offsets and the weight compensation keep their meaning.
  Wrench expected_at_home;
};

struct ComediSettings {
  DaqSettings daq;
  Jr3Settings jr3;
};

// Reads hal.comedi and hal.jr3 (every key checked, unknown keys rejected). `config` gives
// arm.counter_bits, arm.output_limit_v, run.rate_hz, fts.enabled and the FTS constants.
// Throws ConfigError naming file, line and key.
ComediSettings readComediSettings(const YamlSection& comedi, const YamlSection& jr3, const Config& config);

const char* jointKey(int joint);  // "joint1" (pitch), "joint2" (roll): the keys under hal.comedi
const char* arefName(AnalogReference aref);
unsigned arefValue(AnalogReference aref);  // AREF_GROUND ...

}  // namespace armd::comedi
