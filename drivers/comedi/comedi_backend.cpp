#include "comedi/comedi_backend.hpp"

#include <comedi.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace armd::comedi {

namespace {

// The LS7184 gives a clock pulse per quadrature edge and the direction on a separate
// line: normal counting, direction from the counter's UP_DOWN pin (E-series counters
// ignore the quadrature modes, hardware_api.md 0.2). Gate disabled: count while armed.
constexpr unsigned kCounterMode = NI_GPCT_COUNTING_MODE_NORMAL_BITS | NI_GPCT_COUNTING_DIRECTION_HW_UP_DOWN_BITS |
                                  NI_GPCT_STOP_ON_GATE_BITS | NI_GPCT_NO_HARDWARE_DISARM_BITS |
                                  NI_GPCT_RELOAD_SOURCE_FIXED_BITS;

unsigned counterClockSource(const CounterChannel& c) {
  unsigned clock = NI_GPCT_PFI_CLOCK_SRC_BITS(static_cast<unsigned>(c.clock_pfi));
  if (c.count_falling_edge) clock |= NI_GPCT_INVERT_CLOCK_SRC_BIT;
  return clock;
}

std::string hex(unsigned long v) {
  std::ostringstream out;
  out << "0x" << std::hex << v;
  return out.str();
}

}  // namespace

ComediBackend::ComediBackend(const ComediSettings& settings, const SystemCalls& sys) : settings_(settings), sys_(sys) {}

ComediBackend::~ComediBackend() { closeAll(); }

void ComediBackend::closeAll() noexcept {
  writeZero();
  jr3_.reset();
  if (dev_) {
    for (int k = 0; k < n_locked_; ++k) comedi_unlock(dev_, locked_subdevice_[k]);
    n_locked_ = 0;
    comedi_close(dev_);
  }
  dev_ = nullptr;
  outputs_ready_ = false;
}

// --------------------------------------------------------------------------------------
// Real-time path

HalResult ComediBackend::read(RawInputs& in) noexcept {
  if (outputsBlocked()) {  // the fatal handler zeroed: never put a command back, no heartbeat
    for (int i = 0; i < kJoints; ++i) ao_data_[i] = zero_code_[i];
    heartbeat_level_ = 0;
    acknowledgeBlockedOutputs();
  } else {
    heartbeat_level_ ^= heartbeat_data_[0];
  }
  heartbeat_data_[1] = heartbeat_level_;  // the kernel returns every line's level in data[1]
  const double start_s = sys_.monotonic_s();
  const int done = comedi_do_insnlist(dev_, &cycle_list_);
  const double end_s = sys_.monotonic_s();
  // All or error: on failure the kernel does not say which instruction failed.
  if (done != static_cast<int>(cycle_list_.n_insns)) {
    return HalResult::failure(done < 0 ? comedi_errno() : EIO, cycle_what_.c_str());
  }
  ++stats_.cycles;
  stats_.insnlist_sum_s += end_s - start_s;
  stats_.insnlist_max_s = std::max(stats_.insnlist_max_s, end_s - start_s);
  for (int i = 0; i < kJoints; ++i) {
    in.counter[i] = counter_data_[i] & daq_.counter[i].maxdata;
    in.sample_time_s[i] = start_s;  // the counters are the list's first instructions
    const lsampl_t code = ai_data_[i];
    if (code == 0 || code >= daq_.monitor[i].maxdata) return HalResult::failure(ERANGE, ai_range_what_[i].c_str());
    in.monitor_volts[i] = comedi_to_physical(code, &ai_to_volts_[i]);
  }
  in.fts_valid = false;
  if (jr3_) {
    Wrench w;
    const HalResult r = jr3_->read(w);
    if (!r.ok) return r;
    in.fts_raw.force_n = w.force_n - tare_.force_n;
    in.fts_raw.moment_nm = w.moment_nm - tare_.moment_nm;
    in.fts_valid = true;
  }
  return HalResult::success();
}

HalResult ComediBackend::rereadCounter(int joint, std::uint32_t& raw) noexcept {
  if (comedi_do_insnlist(dev_, &reread_list_[joint]) != 1) {
    return HalResult::failure(comedi_errno(), reread_what_[joint].c_str());
  }
  ++stats_.counter_rereads;
  raw = reread_data_[joint] & daq_.counter[joint].maxdata;
  return HalResult::success();
}

HalResult ComediBackend::write(const Vec2& volts) noexcept {
  HalResult result = HalResult::success();
  if (outputsBlocked()) {
    for (int i = 0; i < kJoints; ++i) ao_data_[i] = zero_code_[i];
    acknowledgeBlockedOutputs();
    return result;
  }
  for (int i = 0; i < kJoints; ++i) {
    if (!std::isfinite(volts[i])) {
      ao_data_[i] = zero_code_[i];
      result = HalResult::failure(EINVAL, ao_what_[i].c_str());
      continue;
    }
    // The caller clamps to arm.output_limit_v already; this keeps the code inside the
    // range whatever happens (comedi_from_physical does no range check and would wrap).
    const double v = std::clamp(volts[i], ao_min_v_[i], ao_max_v_[i]);
    const lsampl_t code = comedi_from_physical(v, &ao_from_volts_[i]);
    if (code > daq_.command[i].maxdata) {
      ao_data_[i] = zero_code_[i];
      result = HalResult::failure(ERANGE, ao_what_[i].c_str());
      continue;
    }
    ao_data_[i] = code;
  }
  return result;
}

void ComediBackend::writeZero() noexcept {
  for (int i = 0; i < kJoints; ++i) ao_data_[i] = zero_code_[i];      // the next cycle applies 0 V too
  heartbeat_level_ = 0;                                              // the zero list sets the line low
  if (dev_ && outputs_ready_) comedi_do_insnlist(dev_, &zero_list_);  // best effort: nothing to do if it fails
}

// --------------------------------------------------------------------------------------
// Set-up (non-real-time)

// Calibration: software-calibrated subdevices (M-series) take their polynomial from the
// calibration file; hardware-calibrated ones (E-series, the 6025E) get the file's caldac
// settings applied and the linear polynomial of range and maxdata.
bool ComediBackend::setUpConverter(const ResolvedAnalog& a, comedi_conversion_direction direction,
                                   const comedi_calibration_t* calibration, const std::string& signal,
                                   comedi_polynomial_t* poly, std::string* error) {
  const DaqSettings& s = settings_.daq;
  const std::string where = s.device + ": " + signal + " (subdevice " + std::to_string(a.subdevice) + " channel " +
                            std::to_string(a.channel) + " range " + std::to_string(a.range_index) + ")";
  const int flags = comedi_get_subdevice_flags(dev_, a.subdevice);
  const bool soft = flags >= 0 && (static_cast<unsigned>(flags) & SDF_SOFT_CALIBRATED);
  if (soft && s.calibration != Calibration::kOff) {
    if (!calibration) {
      *error = where +
               ": software-calibrated and there is no calibration file -- run comedi_soft_calibrate as "
               "root, or set hal.comedi.calibration: off";
      return false;
    }
    if (comedi_get_softcal_converter(a.subdevice, a.channel, a.range_index, direction, calibration, poly) < 0) {
      *error = where + ": no polynomial in the calibration file -- run comedi_soft_calibrate again";
      return false;
    }
    return true;
  }
  if (calibration &&
      comedi_apply_parsed_calibration(dev_, a.subdevice, a.channel, a.range_index, a.aref, calibration) < 0) {
    if (s.calibration == Calibration::kRequired) {
      *error = where + ": applying the calibration file failed -- run comedi_calibrate again";
      return false;
    }
    calibration_note_ += "; " + signal + " is not in the file (caldacs left as they are)";
  }
  if (comedi_get_hardcal_converter(dev_, a.subdevice, a.channel, a.range_index, direction, poly) < 0) {
    *error = where + ": comedi_get_hardcal_converter failed: " + comedi_strerror(comedi_errno());
    return false;
  }
  return true;
}

bool ComediBackend::setUpConverters(std::string* error) {
  const DaqSettings& s = settings_.daq;
  comedi_calibration_t* calibration = nullptr;
  std::string path = s.calibration_file;
  if (s.calibration != Calibration::kOff && path.empty()) {
    char* p = comedi_get_default_calibration_path(dev_);
    if (p) {
      path = p;
      std::free(p);
    }
  }
  if (s.calibration != Calibration::kOff && !path.empty()) calibration = comedi_parse_calibration_file(path.c_str());
  if (!calibration && s.calibration == Calibration::kRequired) {
    *error = s.device + ": no calibration file for this board (" + path +
             ") -- run comedi_calibrate (E-series) or comedi_soft_calibrate (M-series) as root, or set "
             "hal.comedi.calibration: auto";
    return false;
  }
  if (calibration)
    calibration_note_ = "calibration file " + path;
  else if (s.calibration == Calibration::kOff)
    calibration_note_ = "calibration off: nominal conversion";
  else
    calibration_note_ = "no calibration file (" + path + "): nominal conversion from range and maxdata";

  bool ok = true;
  for (int i = 0; i < kJoints && ok; ++i) {
    const std::string joint = jointName(i);
    ok = setUpConverter(daq_.monitor[i], COMEDI_TO_PHYSICAL, calibration, joint + " current monitor", &ai_to_volts_[i],
                        error) &&
         setUpConverter(daq_.command[i], COMEDI_FROM_PHYSICAL, calibration, joint + " command", &ao_from_volts_[i],
                        error);
  }
  if (calibration) comedi_cleanup_calibration(calibration);
  if (!ok) return false;

  for (int i = 0; i < kJoints; ++i) {
    const comedi_range& r = *daq_.command[i].range;
    ao_min_v_[i] = std::max(r.min, -s.output_limit_v[i]);
    ao_max_v_[i] = std::min(r.max, s.output_limit_v[i]);
    zero_code_[i] = comedi_from_physical(0.0, &ao_from_volts_[i]);
    if (zero_code_[i] > daq_.command[i].maxdata) {
      *error = s.device + ": " + jointName(i) + " command: 0 V converts to code " + std::to_string(zero_code_[i]) +
               " beyond maxdata (bad calibration polynomial?)";
      return false;
    }
    ao_data_[i] = zero_code_[i];
  }
  return true;
}

bool ComediBackend::setUpCounter(int joint, std::string* error) {
  const CounterChannel& c = settings_.daq.joint[joint].counter;
  const unsigned sub = daq_.counter[joint].subdevice;
  auto fail = [&](const std::string& step) {
    *error = settings_.daq.device + ": " + jointName(joint) + " counter (subdevice " + std::to_string(sub) +
             "): " + step + " failed: " + comedi_strerror(comedi_errno());
    return false;
  };
  // hardware_api.md 2.4: reset, gate, clock, mode, initial count (disarmed), arm.
  if (comedi_reset(dev_, sub) < 0) return fail("comedi_reset");
  if (comedi_set_gate_source(dev_, sub, 0, 0, NI_GPCT_DISABLED_GATE_SELECT) < 0) {
    return fail("comedi_set_gate_source(gate 0 disabled)");
  }
  if (comedi_set_clock_source(dev_, sub, 0, counterClockSource(c), 0) < 0) {
    return fail("comedi_set_clock_source(PFI" + std::to_string(c.clock_pfi) + ")");
  }
  if (comedi_set_counter_mode(dev_, sub, 0, kCounterMode) < 0) return fail("comedi_set_counter_mode");
  if (comedi_data_write(dev_, sub, 0, 0, 0, c.initial_count) < 0) return fail("writing the initial count");
  if (comedi_arm(dev_, sub, NI_GPCT_ARM_IMMEDIATE) < 0) return fail("comedi_arm");
  return true;
}

void ComediBackend::buildInstructionLists() {
  const DaqSettings& s = settings_.daq;
  int n = 0;
  auto add = [&](unsigned insn, unsigned subdev, unsigned chanspec, unsigned count, lsampl_t* data) {
    comedi_insn& x = cycle_insns_[n++];
    x = comedi_insn{};
    x.insn = insn;
    x.subdev = subdev;
    x.chanspec = chanspec;
    x.n = count;
    x.data = data;
  };
  for (int i = 0; i < kJoints; ++i)
    add(INSN_READ, daq_.counter[i].subdevice, daq_.counter[i].chanspec, 1, &counter_data_[i]);
  for (int i = 0; i < kJoints; ++i) {
    const ResolvedAnalog& ai = daq_.monitor[i];
    if (s.ai_settle_ns > 0) {
      // As comedi_data_read_delayed: select the channel (n = 0), let the mux settle, convert.
      add(INSN_READ, ai.subdevice, ai.chanspec, 0, &ai_hint_data_[i]);
      wait_data_[i] = static_cast<lsampl_t>(s.ai_settle_ns);
      add(INSN_WAIT, 0, 0, 1, &wait_data_[i]);
    }
    add(INSN_READ, ai.subdevice, ai.chanspec, 1, &ai_data_[i]);
  }
  for (int i = 0; i < kJoints; ++i)
    add(INSN_WRITE, daq_.command[i].subdevice, daq_.command[i].chanspec, 1, &ao_data_[i]);
  const HeartbeatLine& hb = s.heartbeat;
  if (hb.enabled) {
    heartbeat_data_[0] = lsampl_t{1} << hb.channel;
    heartbeat_data_[1] = heartbeat_level_ = 0;
    add(INSN_BITS, static_cast<unsigned>(hb.subdevice), 0, 2, heartbeat_data_);
  }
  cycle_list_.n_insns = static_cast<unsigned>(n);
  cycle_list_.insns = cycle_insns_;

  for (int i = 0; i < kJoints; ++i) {
    zero_data_[i] = zero_code_[i];
    comedi_insn& z = zero_insns_[i];
    z = comedi_insn{};
    z.insn = INSN_WRITE;
    z.subdev = daq_.command[i].subdevice;
    z.chanspec = daq_.command[i].chanspec;
    z.n = 1;
    z.data = &zero_data_[i];

    comedi_insn& r = reread_insns_[i];
    r = comedi_insn{};
    r.insn = INSN_READ;
    r.subdev = daq_.counter[i].subdevice;
    r.chanspec = daq_.counter[i].chanspec;
    r.n = 1;
    r.data = &reread_data_[i];
    reread_list_[i].n_insns = 1;
    reread_list_[i].insns = &reread_insns_[i];
  }
  zero_list_.n_insns = kJoints;
  zero_list_.insns = zero_insns_;
  if (hb.enabled) {  // the heartbeat line low: no toggle, and no level to mistake for one
    zero_heartbeat_data_[0] = lsampl_t{1} << hb.channel;
    zero_heartbeat_data_[1] = 0;
    comedi_insn& z = zero_insns_[kJoints];
    z = comedi_insn{};
    z.insn = INSN_BITS;
    z.subdev = static_cast<unsigned>(hb.subdevice);
    z.n = 2;
    z.data = zero_heartbeat_data_;
    zero_list_.n_insns = kJoints + 1;
  }
  outputs_ready_ = true;

  std::ostringstream what;
  what << "comedi_do_insnlist on " << s.device << " failed (one list: counters on subdevices "
       << daq_.counter[0].subdevice << " and " << daq_.counter[1].subdevice << ", AI subdevice "
       << daq_.monitor[0].subdevice << " channels " << daq_.monitor[0].channel << " and " << daq_.monitor[1].channel
       << ", AO subdevice " << daq_.command[0].subdevice << " channels " << daq_.command[0].channel << " and "
       << daq_.command[1].channel << "; the kernel does not say which failed)";
  cycle_what_ = what.str();
  for (int i = 0; i < kJoints; ++i) {
    reread_what_[i] = "counter re-read on " + s.device + " subdevice " + std::to_string(daq_.counter[i].subdevice) +
                      " (" + jointName(i) + ") failed";
    ai_range_what_[i] = "AI subdevice " + std::to_string(daq_.monitor[i].subdevice) + " channel " +
                        std::to_string(daq_.monitor[i].channel) + " (" + jointName(i) +
                        " current monitor) reads at the end of its range " + rangeText(*daq_.monitor[i].range);
    ao_what_[i] = "AO subdevice " + std::to_string(daq_.command[i].subdevice) + " channel " +
                  std::to_string(daq_.command[i].channel) + " (" + jointName(i) +
                  "): command not finite or outside the DAC's codes; 0 V stored";
  }
}

bool ComediBackend::tareJr3(std::string* error) {
  const Jr3Settings& j = settings_.jr3;
  tare_ = Wrench{};
  if (j.tare == Jr3Tare::kOff) return true;
  if (j.tare == Jr3Tare::kDriver) {
    if (!jr3_->zeroOffsets(error)) return false;
    sys_.sleep_s(0.1);  // the DSP executes the command within milliseconds
    // The sensor now reads zero at the home pose; put back what the FTS chain expects there.
    tare_.force_n = -j.expected_at_home.force_n;
    tare_.moment_nm = -j.expected_at_home.moment_nm;
    return true;
  }
  Vec3 force_sum = Vec3::Zero(), moment_sum = Vec3::Zero();
  for (int k = 0; k < j.tare_samples; ++k) {
    Wrench w;
    const HalResult r = jr3_->read(w);
    if (!r.ok) {
      *error = std::string(r.what) + " during the tare: " + std::strerror(r.error_number);
      return false;
    }
    force_sum += w.force_n;
    moment_sum += w.moment_nm;
    sys_.sleep_s(j.tare_interval_s);
  }
  // The sensor's own zero offset: the mean reading minus what the SPEC 7 chain expects at
  // the home pose without contact (plate compression, tool weight).
  tare_.force_n = force_sum / j.tare_samples - j.expected_at_home.force_n;
  tare_.moment_nm = moment_sum / j.tare_samples - j.expected_at_home.moment_nm;
  return true;
}

bool ComediBackend::open(std::string* error) {
  const DaqSettings& s = settings_.daq;
  dev_ = comedi_open(s.device.c_str());
  if (!dev_) {
    *error = comediOpenErrorText(s.device, comedi_errno());
    return false;
  }
  if (!resolveDaq(dev_, s, &daq_, error)) return false;

  // Nobody else may drive the outputs or reconfigure the counters while armd runs.
  const unsigned wanted[kMaxLocks] = {daq_.command[0].subdevice, daq_.command[1].subdevice, daq_.counter[0].subdevice,
                                      daq_.counter[1].subdevice,
                                      static_cast<unsigned>(s.heartbeat.enabled ? s.heartbeat.subdevice
                                                                                : daq_.command[0].subdevice)};
  for (unsigned sub : wanted) {
    if (std::find(locked_subdevice_, locked_subdevice_ + n_locked_, sub) != locked_subdevice_ + n_locked_) continue;
    if (comedi_lock(dev_, sub) < 0) {
      *error = s.device + ": subdevice " + std::to_string(sub) +
               " is locked or busy (another program using the board?): " + comedi_strerror(comedi_errno());
      return false;
    }
    locked_subdevice_[n_locked_++] = sub;
  }
  // 0 V at once with the nominal conversion, in case a previous run left the outputs on.
  for (int i = 0; i < kJoints; ++i) {
    const ResolvedAnalog& ao = daq_.command[i];
    comedi_range nominal = *ao.range;
    comedi_data_write(dev_, ao.subdevice, ao.channel, ao.range_index, ao.aref,
                      comedi_from_phys(0.0, &nominal, ao.maxdata));
  }

  if (s.heartbeat.enabled &&
      comedi_dio_config(dev_, static_cast<unsigned>(s.heartbeat.subdevice), static_cast<unsigned>(s.heartbeat.channel),
                        COMEDI_OUTPUT) < 0) {
    *error = s.device + ": heartbeat line: DIO subdevice " + std::to_string(s.heartbeat.subdevice) + " channel " +
             std::to_string(s.heartbeat.channel) + " cannot be made an output: " + comedi_strerror(comedi_errno()) +
             " (hal.comedi.heartbeat)";
    return false;
  }
  if (!setUpConverters(error)) return false;
  buildInstructionLists();
  writeZero();
  for (int i = 0; i < kJoints; ++i) {
    if (!setUpCounter(i, error)) return false;
  }

  // One full cycle list now, so that a list the driver rejects fails here and not in
  // the first cycle (it writes the zero codes).
  RawInputs probe;
  const HalResult r = read(probe);
  if (!r.ok) {
    *error = std::string(r.what) + ": " + comedi_strerror(r.error_number);
    if (r.error_number == ERANGE) *error += " at rest -- check the monitor wiring and range_v";
    return false;
  }
  stats_ = ComediIoStats{};

  if (settings_.jr3.enabled) {
    jr3_ = makeJr3Reader(settings_.jr3, sys_);
    if (!jr3_->open(error)) {
      jr3_.reset();
      return false;
    }
    if (!tareJr3(error)) {
      jr3_.reset();
      return false;
    }
  }
  return true;
}

bool ComediBackend::configureUpDownInputs(std::string* error) {
  const DaqSettings& s = settings_.daq;
  for (int i = 0; i < kJoints; ++i) {
    const int line = s.joint[i].counter.up_down_dio;
    if (comedi_dio_config(dev_, static_cast<unsigned>(s.dio_subdevice), static_cast<unsigned>(line), COMEDI_INPUT) < 0) {
      *error = s.device + ": " + jointName(i) + " up/down line DIO" + std::to_string(line) + " (subdevice " +
               std::to_string(s.dio_subdevice) + "): " + comedi_strerror(comedi_errno()) +
               " (hal.comedi.dio_subdevice, " + jointKey(i) + ".counter.up_down_dio)";
      return false;
    }
  }
  return true;
}

bool ComediBackend::readUpDownLine(int joint, unsigned* level, std::string* error) {
  const DaqSettings& s = settings_.daq;
  const int line = s.joint[joint].counter.up_down_dio;
  if (comedi_dio_read(dev_, static_cast<unsigned>(s.dio_subdevice), static_cast<unsigned>(line), level) < 0) {
    *error = s.device + ": reading the up/down line DIO" + std::to_string(line) + " failed: " +
             comedi_strerror(comedi_errno());
    return false;
  }
  return true;
}

std::string ComediBackend::describeSetup() const {
  std::ostringstream out;
  const DaqSettings& s = settings_.daq;
  out << s.device << ": " << (dev_ ? comedi_get_board_name(dev_) : "?") << "; " << calibration_note_ << "\n";
  for (int i = 0; i < kJoints; ++i) {
    const CounterChannel& c = s.joint[i].counter;
    out << "  " << jointName(i) << ": counter subdevice " << daq_.counter[i].subdevice << " (maxdata "
        << hex(daq_.counter[i].maxdata) << ") clock PFI" << c.clock_pfi << " "
        << (c.count_falling_edge ? "falling" : "rising") << " edge, hardware up/down, initial count " << c.initial_count
        << "; monitor AI " << daq_.monitor[i].subdevice << "/" << daq_.monitor[i].channel << " "
        << rangeText(*daq_.monitor[i].range) << " " << arefName(s.joint[i].monitor.aref) << "; command AO "
        << daq_.command[i].subdevice << "/" << daq_.command[i].channel << " " << rangeText(*daq_.command[i].range)
        << " (0 V = code " << zero_code_[i] << ")\n";
  }
  out << "  one comedi_do_insnlist per cycle (" << cycle_list_.n_insns << " instructions, AI settle " << s.ai_settle_ns
      << " ns); commands are applied one cycle after they are computed\n";
  if (jr3_) {
    out << "  " << jr3_->describe() << "\n";
    out << "  JR3 tare: F " << tare_.force_n.transpose() << " N, M " << tare_.moment_nm.transpose() << " N m\n";
  }
  return out.str();
}

std::unique_ptr<ComediBackend> openComediBackend(const ComediSettings& settings, const SystemCalls& sys,
                                                 std::string* error) {
  std::unique_ptr<ComediBackend> backend(new ComediBackend(settings, sys));
  if (!backend->open(error)) return nullptr;  // the destructor zeroes the outputs and closes
  return backend;
}

std::unique_ptr<Hal> openComediHal(const ComediSettings& settings, std::string* error) {
  return openComediBackend(settings, realSystemCalls(), error);
}

}  // namespace armd::comedi
