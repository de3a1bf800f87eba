#include "comedi/comedi_settings.hpp"

#include <comedi.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace armd::comedi {

namespace {

AnalogReference readAref(const YamlSection& s, AnalogReference fallback) {
  const std::string v = s.choice("aref", arefName(fallback), {"ground", "common", "diff", "other"});
  if (v == "common") return AnalogReference::kCommon;
  if (v == "diff") return AnalogReference::kDiff;
  if (v == "other") return AnalogReference::kOther;
  return AnalogReference::kGround;
}

AnalogChannel readAnalog(const YamlSection& s, AnalogChannel a) {
  a.subdevice = s.integer("subdevice", a.subdevice, Range::between(0, 255));
  a.channel = s.integer("channel", a.channel, Range::between(0, 65535));
  a.range_v = s.number("range_v", a.range_v, {0.0, 1000.0, true});
  a.aref = readAref(s, a.aref);
  s.finish();
  return a;
}

CounterChannel readCounter(const YamlSection& s, CounterChannel c, int counter_bits) {
  c.subdevice = s.integer("subdevice", c.subdevice, Range::between(0, 255));
  // E-series has PFI0..9, M-series PFI0..15: the board's own count is checked at open.
  c.clock_pfi = s.integer("clock_pfi", c.clock_pfi, Range::between(0, 15));
  c.up_down_dio = s.integer("up_down_dio", c.up_down_dio, Range::between(0, 31));
  c.count_falling_edge =
      s.choice("clock_edge", c.count_falling_edge ? "falling" : "rising", {"falling", "rising"}) == "falling";
  const double max_count = std::min(std::ldexp(1.0, counter_bits) - 1.0, 2147483647.0);
  c.initial_count = static_cast<std::uint32_t>(
      s.integer("initial_count", static_cast<int>(c.initial_count), Range::between(0.0, max_count)));
  s.finish();
  return c;
}

JointIo defaultJoint(int joint) {
  JointIo io;
  if (joint == 0) {  // pitch: the old code's counter channel 1, AI 2, AO 1
    io.counter = CounterChannel{12, 3, 7, true, 0};
    io.monitor = AnalogChannel{0, 2, 5.0, AnalogReference::kGround};
    io.command = AnalogChannel{1, 1, 10.0, AnalogReference::kGround};
  } else {  // roll: the old code's counter channel 0, AI 1, AO 0
    io.counter = CounterChannel{11, 8, 6, true, 0};
    io.monitor = AnalogChannel{0, 1, 5.0, AnalogReference::kGround};
    io.command = AnalogChannel{1, 0, 10.0, AnalogReference::kGround};
  }
  return io;
}

void readDaq(const YamlSection& s, const Config& config, DaqSettings* daq) {
  daq->counter_bits = config.arm.counter_bits;
  daq->rate_hz = config.run.rate_hz;
  for (int i = 0; i < kJoints; ++i) daq->output_limit_v[i] = config.arm.drive[i].output_limit_v;

  daq->device = s.text("device", daq->device);
  if (daq->device.empty()) s.fail("device", "expected a device path such as /dev/comedi0");
  // The kernel busy-waits INSN_WAIT with udelay(ns / 1000) and rejects 100000 ns or more.
  daq->ai_settle_ns = s.integer("ai_settle_ns", daq->ai_settle_ns, Range::between(0, 99999));
  const double period_ns = 1e9 / daq->rate_hz;
  if (2.0 * daq->ai_settle_ns > 0.25 * period_ns) {
    s.fail("ai_settle_ns", "two settling waits take more than a quarter of the control period at run.rate_hz");
  }
  const std::string cal = s.choice("calibration", "auto", {"auto", "required", "off"});
  daq->calibration = cal == "required" ? Calibration::kRequired : cal == "off" ? Calibration::kOff : Calibration::kAuto;
  daq->calibration_file = s.text("calibration_file", "");
  daq->driver = s.text("driver", daq->driver);
  daq->board = s.text("board", daq->board);
  if (daq->driver.empty()) s.fail("driver", "expected the comedi driver name, e.g. ni_pcimio");
  if (daq->board.empty()) s.fail("board", "expected the board name, e.g. pci-6025e");
  daq->pfi_subdevice = s.integer("pfi_subdevice", daq->pfi_subdevice, Range::between(0, 255));
  daq->dio_subdevice = s.integer("dio_subdevice", daq->dio_subdevice, Range::between(0, 255));
  {
    const YamlSection hb = s.section("heartbeat");
    daq->heartbeat.enabled = hb.boolean("enabled", false);
    daq->heartbeat.subdevice = hb.integer("subdevice", daq->dio_subdevice, Range::between(0, 255));
    daq->heartbeat.channel = hb.integer("channel", 0, Range::between(0, 31));
    hb.finish();
  }

  for (int i = 0; i < kJoints; ++i) {
    const YamlSection j = s.section(jointKey(i));
    JointIo io = defaultJoint(i);
    io.counter = readCounter(j.section("counter"), io.counter, daq->counter_bits);
    io.monitor = readAnalog(j.section("current_monitor"), io.monitor);
    io.command = readAnalog(j.section("command"), io.command);
    if (io.command.range_v < daq->output_limit_v[i]) {
      j.section("command").fail("range_v", "smaller than arm.output_limit_v of this joint");
    }
    j.finish();
    daq->joint[i] = io;
  }
  const JointIo& a = daq->joint[0];
  const JointIo& b = daq->joint[1];
  if (a.counter.subdevice == b.counter.subdevice) {
    s.section("joint2").section("counter").fail("subdevice", "both joints use the same counter");
  }
  if (a.monitor.subdevice == b.monitor.subdevice && a.monitor.channel == b.monitor.channel) {
    s.section("joint2").section("current_monitor").fail("channel", "both joints use the same AI channel");
  }
  if (a.command.subdevice == b.command.subdevice && a.command.channel == b.command.channel) {
    s.section("joint2").section("command").fail("channel", "both joints use the same AO channel");
  }
  if (a.counter.clock_pfi == b.counter.clock_pfi) {
    s.section("joint2").section("counter").fail("clock_pfi", "both counters are clocked from the same PFI line");
  }
  if (daq->heartbeat.enabled && daq->heartbeat.subdevice == daq->dio_subdevice &&
      (daq->heartbeat.channel == a.counter.up_down_dio || daq->heartbeat.channel == b.counter.up_down_dio)) {
    s.section("heartbeat").fail("channel", "is a counter's up/down line (jointN.counter.up_down_dio)");
  }
  s.finish();
}

void readJr3(const YamlSection& s, const Config& config, Jr3Settings* jr3) {
  jr3->enabled = config.fts.enabled;
  const std::string driver = s.choice("driver", "comedi", {"comedi", "ioctl"});
  jr3->driver = driver == "ioctl" ? Jr3Driver::kIoctl : Jr3Driver::kComedi;
  const bool comedi = jr3->driver == Jr3Driver::kComedi;
  jr3->device = s.text("device", comedi ? "/dev/comedi1" : "/dev/jr3");
  if (jr3->device.empty()) s.fail("device", "expected a device path");
  jr3->sensor = s.integer("sensor", 0, Range::between(0, 3));
  jr3->filter = s.integer("filter", 1, Range::between(0, 6));
  const std::string numbering = s.choice("ioctl_numbering", "prats_v0.3", {"prats_v0.3", "uc3m_2017"});
  jr3->ioctl_numbering = numbering == "uc3m_2017" ? Jr3IoctlNumbering::kUc3m2017 : Jr3IoctlNumbering::kPratsV03;
  if (!comedi && jr3->ioctl_numbering == Jr3IoctlNumbering::kPratsV03 && jr3->sensor > 1) {
    s.fail("sensor", "jr3pci-linux v0.3 numbering has ioctls for sensors 0 and 1 only");
  }
  jr3->force_scale_n_per_unit = s.number("force_scale_n_per_unit", comedi ? 1000.0 : 1.0, Range::positive());
  jr3->moment_scale_nm_per_unit = s.number("moment_scale_nm_per_unit", comedi ? 1000.0 : 0.1, Range::positive());
  const std::string tare = s.choice("tare", "software", {"software", "driver", "off"});
  jr3->tare = tare == "driver" ? Jr3Tare::kDriver : tare == "off" ? Jr3Tare::kOff : Jr3Tare::kSoftware;
  if (comedi && jr3->tare == Jr3Tare::kDriver) {
    s.fail("tare", "the comedi jr3_pci driver cannot zero offsets; use 'software'");
  }
  jr3->tare_samples = s.integer("tare_samples", jr3->tare_samples, Range::between(1, 100000));
  jr3->tare_interval_s = s.number("tare_interval_s", jr3->tare_interval_s, Range::between(0.0, 1.0));
  jr3->startup_timeout_s = s.number("startup_timeout_s", jr3->startup_timeout_s, Range::between(0.0, 600.0));
  s.finish();
  jr3->expected_at_home = simulatedFtsReading(config.fts.processing, Vec3::Zero(), config.arm.home_position_rad);
}

}  // namespace

const char* jointKey(int joint) { return joint == 0 ? "joint1" : "joint2"; }

const char* arefName(AnalogReference aref) {
  switch (aref) {
    case AnalogReference::kCommon:
      return "common";
    case AnalogReference::kDiff:
      return "diff";
    case AnalogReference::kOther:
      return "other";
    case AnalogReference::kGround:
      break;
  }
  return "ground";
}

unsigned arefValue(AnalogReference aref) {
  switch (aref) {
    case AnalogReference::kCommon:
      return AREF_COMMON;
    case AnalogReference::kDiff:
      return AREF_DIFF;
    case AnalogReference::kOther:
      return AREF_OTHER;
    case AnalogReference::kGround:
      break;
  }
  return AREF_GROUND;
}

ComediSettings readComediSettings(const YamlSection& comedi, const YamlSection& jr3, const Config& config) {
  ComediSettings out;
  readDaq(comedi, config, &out.daq);
  readJr3(jr3, config, &out.jr3);
  return out;
}

}  // namespace armd::comedi
