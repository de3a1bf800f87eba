#include "comedi/rig_tools.hpp"

#include <comedilib.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "armd/core/counter_unwrap.hpp"
#include "comedi/comedi_backend.hpp"
#include "comedi/daq_layout.hpp"

namespace armd::comedi {

bool zeroAllOutputs(const ComediSettings& settings, std::vector<std::string>* lines, std::string* error) {
  const DaqSettings& s = settings.daq;
  comedi_t* dev = comedi_open(s.device.c_str());
  if (!dev) {
    *error = comediOpenErrorText(s.device, comedi_errno());
    return false;
  }
  struct Closer {
    comedi_t* dev;
    ~Closer() { comedi_close(dev); }
  } closer{dev};
  if (!checkDaqIdentity(dev, s, error)) return false;
  // The calibrated zero where the board has a calibration file (issue 18): the software
  // polynomial of a soft-calibrated subdevice, else the caldacs set from the file and the
  // nominal code; without a file, the nominal code.
  comedi_calibration_t* calibration = nullptr;
  std::string cal_path = s.calibration_file;
  if (s.calibration != Calibration::kOff && cal_path.empty()) {
    if (char* p = comedi_get_default_calibration_path(dev)) {
      cal_path = p;
      std::free(p);
    }
  }
  if (s.calibration != Calibration::kOff && !cal_path.empty()) calibration = comedi_parse_calibration_file(cal_path.c_str());
  struct CalibrationCleanup {
    comedi_calibration_t* c;
    ~CalibrationCleanup() {
      if (c) comedi_cleanup_calibration(c);
    }
  } cleanup{calibration};
  bool ok = true;
  int written = 0;
  const int n_subdevices = comedi_get_n_subdevices(dev);
  for (int sub = 0; sub < n_subdevices; ++sub) {
    const unsigned u = static_cast<unsigned>(sub);
    if (comedi_get_subdevice_type(dev, u) != COMEDI_SUBD_AO) continue;
    const int channels = comedi_get_n_channels(dev, u);
    for (int ch = 0; ch < channels; ++ch) {
      const unsigned c = static_cast<unsigned>(ch);
      comedi_range* range = comedi_get_range(dev, u, c, 0);
      const lsampl_t maxdata = comedi_get_maxdata(dev, u, c);
      lsampl_t code = range ? comedi_from_phys(0.0, range, maxdata) : maxdata / 2 + 1;
      const char* how = "nominal";
      if (calibration) {
        const int flags = comedi_get_subdevice_flags(dev, u);
        comedi_polynomial_t poly;
        if (flags >= 0 && (static_cast<unsigned>(flags) & SDF_SOFT_CALIBRATED) &&
            comedi_get_softcal_converter(u, c, 0, COMEDI_FROM_PHYSICAL, calibration, &poly) == 0) {
          code = comedi_from_physical(0.0, &poly);
          how = "calibrated";
        } else if (comedi_apply_parsed_calibration(dev, u, c, 0, AREF_GROUND, calibration) == 0) {
          how = "calibrated";  // the caldacs now hold the file's values: the nominal code is the calibrated zero
        }
      }
      char line[160];
      if (comedi_data_write(dev, u, c, 0, AREF_GROUND, code) < 0) {
        const int err = comedi_errno();
        *error = s.device + ": writing 0 V to AO subdevice " + std::to_string(sub) + " channel " + std::to_string(ch) +
                 " failed: " + comedi_strerror(err) +
                 (err == EBUSY || err == EACCES ? " (locked: is armd still running? stop or kill it first)" : "");
        ok = false;
        continue;
      }
      std::snprintf(line, sizeof line, "AO subdevice %d channel %d: 0 V (code %u, %s)", sub, ch, code, how);
      lines->push_back(line);
      ++written;
    }
  }
  const HeartbeatLine& hb = s.heartbeat;
  if (hb.enabled) {
    const unsigned sub = static_cast<unsigned>(hb.subdevice), ch = static_cast<unsigned>(hb.channel);
    if (comedi_dio_config(dev, sub, ch, COMEDI_OUTPUT) < 0 || comedi_dio_write(dev, sub, ch, 0) < 0) {
      *error = s.device + ": heartbeat line (DIO subdevice " + std::to_string(hb.subdevice) + " channel " +
               std::to_string(hb.channel) + ") could not be set low: " + comedi_strerror(comedi_errno());
      ok = false;
    } else {
      lines->push_back("heartbeat DIO subdevice " + std::to_string(hb.subdevice) + " channel " +
                       std::to_string(hb.channel) + ": low");
    }
  }
  if (ok && written == 0) {
    *error = s.device + ": the board has no analogue output subdevice";
    ok = false;
  }
  return ok;
}

namespace {

std::string jointText(int joint) { return jointName(joint); }

void judge(const ProbeSettings& probe, int joint, const DaqSettings& daq, JointProbeResult* r) {
  const double sweep_rad = probe.sweep_deg * M_PI / 180.0;
  const double expected_counts = sweep_rad / probe.rad_per_count[joint];
  const double span = static_cast<double>(r->max_count - r->min_count);
  const std::string who = jointText(joint);
  const std::string line = "DIO" + std::to_string(daq.joint[joint].counter.up_down_dio);
  char text[400];
  r->excursion_deg = span * probe.rad_per_count[joint] * 180.0 / M_PI;
  r->counts_per_rad_measured = span / sweep_rad;
  r->moved = span >= 0.05 * expected_counts;
  if (!r->moved) {
    std::snprintf(text, sizeof text,
                  "%s: the counter moved %.0f counts, under 5 %% of the %.0f expected for %.0f deg: the joint was not "
                  "turned, or its LS7184 CLK output does not reach PFI%d",
                  who.c_str(), span, expected_counts, probe.sweep_deg, daq.joint[joint].counter.clock_pfi);
    r->verdict.push_back(text);
    return;
  }
  // Direction: counts must rise and fall, with the up/down line at one level while rising
  // and at the other while falling.
  const double rising_high =
      r->rising_samples ? static_cast<double>(r->rising_with_line_high) / static_cast<double>(r->rising_samples) : 0.0;
  const double falling_high = r->falling_samples ? static_cast<double>(r->falling_with_line_high) /
                                                       static_cast<double>(r->falling_samples)
                                                 : 0.0;
  const bool both_ways = r->rising_samples > 0 && r->falling_samples > 0;
  const bool line_follows = both_ways && ((rising_high >= 0.9 && falling_high <= 0.1) ||
                                          (rising_high <= 0.1 && falling_high >= 0.9));
  if (line_follows) {
    r->direction_ok = true;
    std::snprintf(text, sizeof text, "%s: direction plausible: the count rises and falls, %s %s while counting up",
                  who.c_str(), line.c_str(), rising_high >= 0.9 ? "high" : "low");
  } else if (!both_ways && r->line_seen_low && r->line_seen_high) {
    std::snprintf(text, sizeof text,
                  "%s: the count only %s although %s changed level: the up/down signal does not reach the counter's "
                  "UP_DOWN input (wiring of the LS7184 U/D output)",
                  who.c_str(), r->rising_samples ? "rose" : "fell", line.c_str());
  } else if (!both_ways) {
    std::snprintf(text, sizeof text,
                  "%s: the count only %s and %s never changed level: turn the joint back as well; if you did, the "
                  "LS7184 U/D output is not wired to %s (jointN.counter.up_down_dio)",
                  who.c_str(), r->rising_samples ? "rose" : "fell", line.c_str(), line.c_str());
  } else {
    std::snprintf(text, sizeof text,
                  "%s: the count rises and falls but %s does not follow the direction (high in %.0f %% of the rising "
                  "and %.0f %% of the falling samples): %s is not this counter's up/down line",
                  who.c_str(), line.c_str(), 100.0 * rising_high, 100.0 * falling_high, line.c_str());
  }
  r->verdict.push_back(text);
  if (r->first_move < 0) {
    std::snprintf(text, sizeof text,
                  "%s: the first movement counted DOWN: if you turned it in +q first, the direction is inverted "
                  "(swap the LS7184's A/B inputs)",
                  who.c_str());
    r->verdict.push_back(text);
    r->direction_ok = false;
  }
  // Counts per radian: the excursion through the configured conversion against the sweep
  // the operator was asked to make (a hand sweep: within 30 %).
  r->scale_ok = std::abs(r->excursion_deg - probe.sweep_deg) <= 0.3 * probe.sweep_deg;
  std::snprintf(text, sizeof text,
                "%s: %.0f counts = %.1f deg with the configured %.0f counts/rad (asked for %.0f deg): %s", who.c_str(),
                span, r->excursion_deg, 1.0 / probe.rad_per_count[joint], probe.sweep_deg,
                r->scale_ok ? "counts per radian plausible"
                            : "counts per radian NOT plausible -- check encoder_counts_per_motor_rev, gear_ratio "
                              "and the LS7184's X1/X2/X4 mode");
  r->verdict.push_back(text);
}

}  // namespace

bool probeJoints(const ComediSettings& settings, const ProbeSettings& probe, const SystemCalls& sys,
                 JointProbeResult results[kJoints], void (*progress)(const std::string& line), bool (*stop)(),
                 std::string* error) {
  ComediSettings quiet = settings;
  quiet.jr3.enabled = false;   // the counters and up/down lines only
  quiet.daq.heartbeat.enabled = false;  // no toggling: an external watchdog keeps the drives off
  std::unique_ptr<ComediBackend> daq = openComediBackend(quiet, sys, error);  // outputs at 0 V from here on
  if (!daq) return false;
  if (!daq->configureUpDownInputs(error)) return false;
  CounterUnwrapper unwrap[kJoints] = {CounterUnwrapper(settings.daq.counter_bits),
                                      CounterUnwrapper(settings.daq.counter_bits)};
  std::int64_t last[kJoints] = {0, 0};
  for (int i = 0; i < kJoints; ++i) {
    results[i] = JointProbeResult{};
    std::uint32_t raw = 0;
    const HalResult r = daq->rereadCounter(i, raw);
    if (!r.ok) {
      *error = std::string(r.what) + ": " + comedi_strerror(r.error_number);
      return false;
    }
    unwrap[i].reset(raw);
  }
  const double start_s = sys.monotonic_s();
  double next_progress_s = start_s;
  while (sys.monotonic_s() - start_s < probe.duration_s && !(stop && stop())) {
    sys.sleep_s(probe.sample_period_s);
    for (int i = 0; i < kJoints; ++i) {
      std::uint32_t raw = 0;
      const HalResult r = daq->rereadCounter(i, raw);
      unsigned level = 0;
      if (!r.ok || !daq->readUpDownLine(i, &level, error)) {
        if (!r.ok) *error = std::string(r.what) + ": " + comedi_strerror(r.error_number);
        return false;
      }
      JointProbeResult& res = results[i];
      const std::int64_t count = unwrap[i].update(raw);
      res.min_count = std::min(res.min_count, count);
      res.max_count = std::max(res.max_count, count);
      (level ? res.line_seen_high : res.line_seen_low) = true;
      if (count > last[i]) {
        ++res.rising_samples;
        if (level) ++res.rising_with_line_high;
      } else if (count < last[i]) {
        ++res.falling_samples;
        if (level) ++res.falling_with_line_high;
      }
      const double threshold = 0.05 * probe.sweep_deg * M_PI / 180.0 / probe.rad_per_count[i];
      if (res.first_move == 0 && std::abs(static_cast<double>(count)) > threshold) res.first_move = count > 0 ? 1 : -1;
      last[i] = count;
    }
    if (progress && sys.monotonic_s() >= next_progress_s) {
      next_progress_s += 0.5;
      char line[200];
      std::snprintf(line, sizeof line, "t %4.1f s   joint 1: %+9lld counts %+7.1f deg   joint 2: %+9lld counts %+7.1f deg",
                    sys.monotonic_s() - start_s, static_cast<long long>(last[0]),
                    static_cast<double>(last[0]) * probe.rad_per_count[0] * 180.0 / M_PI,
                    static_cast<long long>(last[1]), static_cast<double>(last[1]) * probe.rad_per_count[1] * 180.0 / M_PI);
      progress(line);
    }
  }
  for (int i = 0; i < kJoints; ++i) judge(probe, i, settings.daq, &results[i]);
  return true;
}

}  // namespace armd::comedi
