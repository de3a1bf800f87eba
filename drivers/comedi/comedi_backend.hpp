// The rig's HAL backend: an NI PCI-6025E through comedilib (counters fed by LS7184
// quadrature-to-clock/direction converters, current monitors on AI, current commands on
// AO) plus an optional JR3 force/torque sensor (jr3.hpp). docs/rig.md has the wiring,
// the schema of hal.comedi / hal.jr3 and what to confirm on the rig.
//
// One cycle is ONE comedi_do_insnlist call, prebuilt at open:
//   [counter joint 1, counter joint 2,
//    AI joint 1 (mux hint, INSN_WAIT ai_settle_ns, read), AI joint 2 (same),
//    AO joint 1 <- stored code, AO joint 2 <- stored code]
// read() runs it; write() only converts the command volts to DAC codes and stores them.
// So the command computed in cycle k reaches the drives at the start of cycle k+1: a
// one-cycle computation delay (the simulated backend's computation_delay_cycles: 1).
// writeZero() runs a separate AO-only list at once and also zeroes the stored codes.
//
// Conversions: AI codes -> volts and volts -> AO codes through comedilib's calibration
// polynomials (comedi_get_hardcal_converter, or comedi_get_softcal_converter on
// software-calibrated subdevices); the controller does counts -> rad and volts -> N m.
// An AI code at either end of its range (0 or maxdata) is reported as a read failure
// naming the channel (ERANGE), never as a number or NaN.
//
// Heartbeat (hal.comedi.heartbeat): the list's last instruction toggles one DIO line, so
// the line toggles at the control rate only while whole cycles succeed; writeZero() sets
// it low. Once outputsBlocked() (the fatal-signal handler zeroed), read() and write() keep
// the stored codes at zero and stop the heartbeat.
//
// read(), rereadCounter(), write() and writeZero() are real-time safe: no allocation, no
// locks, no logging, no exceptions; only the comedilib / ioctl calls themselves. Failure
// messages are owned by the backend and built at open.
#pragma once

#include <comedilib.h>

#include <cstdint>
#include <memory>
#include <string>

#include "armd/runtime/hal.hpp"
#include "comedi/comedi_settings.hpp"
#include "comedi/daq_layout.hpp"
#include "comedi/jr3.hpp"
#include "comedi/system_calls.hpp"

namespace armd::comedi {

// Timing of the cycle's insnlist (for the rig's open item "cost per cycle").
struct ComediIoStats {
  std::uint64_t cycles = 0;
  double insnlist_sum_s = 0.0;
  double insnlist_max_s = 0.0;
  std::uint64_t counter_rereads = 0;
};

class ComediBackend final : public Hal {
 public:
  ~ComediBackend() override;  // zero volts on the outputs, unlock, close
  ComediBackend(const ComediBackend&) = delete;
  ComediBackend& operator=(const ComediBackend&) = delete;

  const char* name() const override { return "comedi"; }
  HalResult read(RawInputs& in) noexcept override;
  HalResult rereadCounter(int joint, std::uint32_t& raw) noexcept override;
  HalResult write(const Vec2& volts) noexcept override;
  void writeZero() noexcept override;

  // Non-real-time diagnostics.
  std::string describeSetup() const;  // signals, ranges, calibration, counters, JR3, tare
  const ComediIoStats& ioStats() const { return stats_; }
  const Wrench& jr3Tare() const { return tare_; }                    // subtracted from every JR3 reading
  lsampl_t commandCode(int joint) const { return ao_data_[joint]; }  // applied by the next read()
  lsampl_t zeroCode(int joint) const { return zero_code_[joint]; }
  // For `armd probe` (non-real-time): the up/down lines (hal.comedi.dio_subdevice,
  // jointN.counter.up_down_dio) made inputs, and one read.
  bool configureUpDownInputs(std::string* error);
  bool readUpDownLine(int joint, unsigned* level, std::string* error);

 private:
  friend std::unique_ptr<ComediBackend> openComediBackend(const ComediSettings&, const SystemCalls&, std::string*);
  ComediBackend(const ComediSettings& settings, const SystemCalls& sys);
  bool open(std::string* error);
  bool setUpConverters(std::string* error);
  bool setUpConverter(const ResolvedAnalog& a, comedi_conversion_direction direction,
                      const comedi_calibration_t* calibration, const std::string& signal, comedi_polynomial_t* poly,
                      std::string* error);
  bool setUpCounter(int joint, std::string* error);
  void buildInstructionLists();
  bool tareJr3(std::string* error);
  void closeAll() noexcept;

  static constexpr int kMaxCycleInsns = 11;  // counters 2, AI 3 each, AO 2, heartbeat 1

  ComediSettings settings_;
  SystemCalls sys_;
  comedi_t* dev_ = nullptr;
  ResolvedDaq daq_;
  static constexpr int kMaxLocks = 5;  // AO (one or two subdevices), both counters, the heartbeat's DIO
  unsigned locked_subdevice_[kMaxLocks] = {0, 0, 0, 0, 0};
  int n_locked_ = 0;
  comedi_polynomial_t ai_to_volts_[kJoints] = {};
  comedi_polynomial_t ao_from_volts_[kJoints] = {};
  double ao_min_v_[kJoints] = {0.0, 0.0};
  double ao_max_v_[kJoints] = {0.0, 0.0};
  lsampl_t zero_code_[kJoints] = {0, 0};
  bool outputs_ready_ = false;  // AO resolved: writeZero() may run
  std::string calibration_note_;

  // The cycle's list and its data.
  comedi_insn cycle_insns_[kMaxCycleInsns] = {};
  comedi_insnlist cycle_list_ = {};
  lsampl_t counter_data_[kJoints] = {0, 0};
  lsampl_t ai_data_[kJoints] = {0, 0};
  lsampl_t ai_hint_data_[kJoints] = {0, 0};
  lsampl_t wait_data_[kJoints] = {0, 0};
  lsampl_t ao_data_[kJoints] = {0, 0};  // the stored command codes
  lsampl_t heartbeat_data_[2] = {0, 0};  // INSN_BITS: mask, bits
  lsampl_t heartbeat_level_ = 0;          // toggled by every read()
  // writeZero's list (and the heartbeat line low) and the re-read lists.
  comedi_insn zero_insns_[kJoints + 1] = {};
  lsampl_t zero_heartbeat_data_[2] = {0, 0};
  comedi_insnlist zero_list_ = {};
  lsampl_t zero_data_[kJoints] = {0, 0};
  comedi_insn reread_insns_[kJoints] = {};
  comedi_insnlist reread_list_[kJoints] = {};
  lsampl_t reread_data_[kJoints] = {0, 0};

  std::unique_ptr<Jr3Reader> jr3_;
  Wrench tare_;
  ComediIoStats stats_;

  // Failure messages (built at open, never changed afterwards).
  std::string cycle_what_;
  std::string reread_what_[kJoints];
  std::string ai_range_what_[kJoints];
  std::string ao_what_[kJoints];
};

// Opens and configures everything (non-real-time): checks every signal against the
// board, locks the AO and counter subdevices, writes 0 V, applies the calibration,
// resets/configures/arms the counters, runs one cycle list, opens the JR3 (waiting for
// jr3_pci's start-up) and tares it. On failure: nullptr, outputs at 0 V, devices closed,
// and a message naming the device and what to check.
std::unique_ptr<ComediBackend> openComediBackend(const ComediSettings& settings, const SystemCalls& sys,
                                                 std::string* error);

// What the armd program calls: openComediBackend with the real system calls.
std::unique_ptr<Hal> openComediHal(const ComediSettings& settings, std::string* error);

// For --check: opens the devices, prints driver, board, every subdevice with its ranges,
// the configured signals (with the present counter and monitor readings) and the JR3's
// model, serial and full scales. Only information calls and INSN_READs: nothing is
// configured or written (comedilib itself always opens O_RDWR). `ok` (optional) is set
// false if a device is missing or a configured signal does not fit the board.
std::string describeComediDevices(const ComediSettings& settings, bool* ok = nullptr);
std::string describeComediDevices(const ComediSettings& settings, const SystemCalls& sys, bool* ok);

}  // namespace armd::comedi
