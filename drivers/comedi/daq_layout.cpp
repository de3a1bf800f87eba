#include "comedi/daq_layout.hpp"

#include <cerrno>
#include <cstdint>
#include <sstream>

namespace armd::comedi {

namespace {

std::string hex(unsigned long v) {
  std::ostringstream out;
  out << "0x" << std::hex << v;
  return out.str();
}

unsigned arefFlag(unsigned aref) {
  switch (aref) {
    case AREF_COMMON:
      return SDF_COMMON;
    case AREF_DIFF:
      return SDF_DIFF;
    case AREF_OTHER:
      return SDF_OTHER;
    default:
      return SDF_GROUND;
  }
}

// Subdevice exists, has the type and the channel. `key` is the configuration key prefix.
bool checkSubdevice(comedi_t* dev, const std::string& path, int subdevice, int channel, int type,
                    const std::string& signal, const std::string& key, std::string* error) {
  const int n = comedi_get_n_subdevices(dev);
  if (subdevice >= n) {
    *error = path + ": " + signal + ": subdevice " + std::to_string(subdevice) + " does not exist (the board has " +
             std::to_string(n) + "; " + key + ".subdevice)";
    return false;
  }
  const unsigned sub = static_cast<unsigned>(subdevice);
  const int actual = comedi_get_subdevice_type(dev, sub);
  if (actual != type) {
    std::string hint;
    if (type == COMEDI_SUBD_COUNTER && actual == COMEDI_SUBD_UNUSED) {
      hint =
          " -- since 2007 ni_pcimio puts the E-series counters on subdevices 11 and 12; subdevice 4 of the "
          "old lab code is unused (hardware_api.md)";
    }
    *error = path + ": " + signal + ": subdevice " + std::to_string(subdevice) + " is " + subdeviceTypeName(actual) +
             ", not " + subdeviceTypeName(type) + " (" + key + ".subdevice)" + hint;
    return false;
  }
  const int channels = comedi_get_n_channels(dev, sub);
  if (channel >= channels) {
    *error = path + ": " + signal + ": subdevice " + std::to_string(subdevice) + " has " + std::to_string(channels) +
             " channels, channel " + std::to_string(channel) + " does not exist (" + key + ".channel)";
    return false;
  }
  return true;
}

bool resolveAnalog(comedi_t* dev, const std::string& path, const AnalogChannel& a, int type, const std::string& signal,
                   const std::string& key, ResolvedAnalog* out, std::string* error) {
  if (!checkSubdevice(dev, path, a.subdevice, a.channel, type, signal, key, error)) return false;
  out->subdevice = static_cast<unsigned>(a.subdevice);
  out->channel = static_cast<unsigned>(a.channel);
  out->aref = arefValue(a.aref);
  const int flags = comedi_get_subdevice_flags(dev, out->subdevice);
  if (flags >= 0 && !(static_cast<unsigned>(flags) & arefFlag(out->aref))) {
    *error = path + ": " + signal + ": subdevice " + std::to_string(a.subdevice) + " cannot do aref " +
             arefName(a.aref) + " (" + key + ".aref)";
    return false;
  }
  const int index = comedi_find_range(dev, out->subdevice, out->channel, UNIT_volt, -a.range_v, a.range_v);
  if (index < 0) {
    std::ostringstream msg;
    msg << path << ": " << signal << ": no range of subdevice " << a.subdevice << " channel " << a.channel
        << " holds +-" << a.range_v << " V (" << key << ".range_v); it has "
        << rangesText(dev, out->subdevice, out->channel);
    *error = msg.str();
    return false;
  }
  out->range_index = static_cast<unsigned>(index);
  out->range = comedi_get_range(dev, out->subdevice, out->channel, out->range_index);
  out->maxdata = comedi_get_maxdata(dev, out->subdevice, out->channel);
  if (!out->range || out->maxdata == 0) {
    *error = path + ": " + signal + ": no range or maxdata for subdevice " + std::to_string(a.subdevice);
    return false;
  }
  out->chanspec = CR_PACK(out->channel, out->range_index, out->aref);
  return true;
}

}  // namespace

const char* jointName(int joint) { return joint == 0 ? "joint 1 (pitch)" : "joint 2 (roll)"; }

const char* subdeviceTypeName(int type) {
  switch (type) {
    case COMEDI_SUBD_UNUSED:
      return "unused";
    case COMEDI_SUBD_AI:
      return "analog input";
    case COMEDI_SUBD_AO:
      return "analog output";
    case COMEDI_SUBD_DI:
      return "digital input";
    case COMEDI_SUBD_DO:
      return "digital output";
    case COMEDI_SUBD_DIO:
      return "digital I/O";
    case COMEDI_SUBD_COUNTER:
      return "counter";
    case COMEDI_SUBD_TIMER:
      return "timer";
    case COMEDI_SUBD_MEMORY:
      return "memory";
    case COMEDI_SUBD_CALIB:
      return "calibration";
    case COMEDI_SUBD_PROC:
      return "processor";
    case COMEDI_SUBD_SERIAL:
      return "serial";
    case COMEDI_SUBD_PWM:
      return "pwm";
    default:
      return "unknown";
  }
}

std::string rangeText(const comedi_range& range) {
  std::ostringstream out;
  out << "[" << range.min << ", " << range.max << "]";
  if (range.unit == UNIT_volt)
    out << " V";
  else if (range.unit == UNIT_mA)
    out << " mA";
  return out.str();
}

std::string rangesText(comedi_t* dev, unsigned subdevice, unsigned channel) {
  std::string out;
  const int n = comedi_get_n_ranges(dev, subdevice, channel);
  for (int r = 0; r < n; ++r) {
    const comedi_range* range = comedi_get_range(dev, subdevice, channel, static_cast<unsigned>(r));
    if (!range) continue;
    if (!out.empty()) out += ", ";
    out += std::to_string(r) + ": " + rangeText(*range);
  }
  return out.empty() ? "no ranges" : out;
}

std::string comediOpenErrorText(const std::string& path, int err) {
  std::string out = path;
  out += ": ";
  out += comedi_strerror(err);
  out += " -- ";
  if (err == EACCES || err == EPERM) {
    out +=
        "is the user in the iocard group (udev rule 90-comedi.rules: MODE 0660, GROUP iocard)? "
        "Log in again after adding the group.";
  } else if (err == ENOENT) {
    out +=
        "is the ni_pcimio module loaded (PCI boards attach by themselves: dmesg | grep comedi) and is this "
        "the board's minor? Is the user in the iocard group?";
  } else {
    out += "is a board attached to this minor (dmesg | grep comedi, comedi_board_info ";
    out += path;
    out += ")?";
  }
  out += " (docs/rig.md)";
  return out;
}

bool checkDaqIdentity(comedi_t* dev, const DaqSettings& settings, std::string* error) {
  const char* driver = comedi_get_driver_name(dev);
  const char* board = comedi_get_board_name(dev);
  const std::string found_driver = driver ? driver : "?", found_board = board ? board : "?";
  if (found_driver == settings.driver && found_board == settings.board) return true;
  *error = settings.device + ": found driver " + found_driver + ", board " + found_board + "; expected driver " +
           settings.driver + ", board " + settings.board +
           " (hal.comedi.driver / hal.comedi.board). Comedi numbers its devices in the order the drivers attach: "
           "see comedi_board_info on each /dev/comediN and set hal.comedi.device (and hal.jr3.device) to match";
  return false;
}

bool resolveDaq(comedi_t* dev, const DaqSettings& settings, ResolvedDaq* out, std::string* error) {
  const std::string& path = settings.device;
  if (!checkDaqIdentity(dev, settings, error)) return false;
  const lsampl_t counter_mask = static_cast<lsampl_t>((std::uint64_t{1} << settings.counter_bits) - 1);
  // The PFI lines a counter can be clocked from: NI_GPCT_PFI_CLOCK_SRC_BITS(x) of a line the
  // board does not have selects another source without an error (E-series: 10 lines).
  if (!checkSubdevice(dev, path, settings.pfi_subdevice, 0, COMEDI_SUBD_DIO, "PFI lines", "hal.comedi.pfi_subdevice",
                      error)) {
    return false;
  }
  const int pfi_lines = comedi_get_n_channels(dev, static_cast<unsigned>(settings.pfi_subdevice));
  if (settings.heartbeat.enabled &&
      !checkSubdevice(dev, path, settings.heartbeat.subdevice, settings.heartbeat.channel, COMEDI_SUBD_DIO,
                      "heartbeat line", "hal.comedi.heartbeat", error)) {
    return false;
  }
  for (int i = 0; i < kJoints; ++i) {
    const JointIo& io = settings.joint[i];
    const std::string key = std::string("hal.comedi.") + jointKey(i);
    const std::string who = jointName(i);
    if (io.counter.clock_pfi >= pfi_lines) {
      *error = path + ": " + who + " counter: clock_pfi " + std::to_string(io.counter.clock_pfi) + ", but the " +
               settings.board + " has PFI0..PFI" + std::to_string(pfi_lines - 1) + " (subdevice " +
               std::to_string(settings.pfi_subdevice) + " has " + std::to_string(pfi_lines) + " lines; " + key +
               ".counter.clock_pfi)";
      return false;
    }
    if (!checkSubdevice(dev, path, io.counter.subdevice, 0, COMEDI_SUBD_COUNTER, who + " counter", key + ".counter",
                        error)) {
      return false;
    }
    ResolvedCounter& c = out->counter[i];
    c.subdevice = static_cast<unsigned>(io.counter.subdevice);
    c.maxdata = comedi_get_maxdata(dev, c.subdevice, 0);
    c.chanspec = CR_PACK(0, 0, 0);
    if (c.maxdata != counter_mask) {
      *error = path + ": " + who + " counter: subdevice " + std::to_string(c.subdevice) + " has maxdata " +
               hex(c.maxdata) + ", but arm.counter_bits = " + std::to_string(settings.counter_bits) + " means " +
               hex(counter_mask) +
               " (a general-purpose counter of an E-series board is 24 bits; subdevice 13 "
               "is the 4-bit frequency output)";
      return false;
    }
    if (static_cast<lsampl_t>(io.counter.initial_count) > c.maxdata) {
      *error = path + ": " + who + " counter: initial_count beyond maxdata " + hex(c.maxdata);
      return false;
    }
    if (!resolveAnalog(dev, path, io.monitor, COMEDI_SUBD_AI, who + " current monitor", key + ".current_monitor",
                       &out->monitor[i], error)) {
      return false;
    }
    if (!resolveAnalog(dev, path, io.command, COMEDI_SUBD_AO, who + " command", key + ".command", &out->command[i],
                       error)) {
      return false;
    }
    const comedi_range& r = *out->command[i].range;
    if (r.min > -settings.output_limit_v[i] || r.max < settings.output_limit_v[i]) {
      std::ostringstream msg;
      msg << path << ": " << who << " command: AO range " << rangeText(r) << " does not hold arm.output_limit_v "
          << settings.output_limit_v[i] << " V";
      *error = msg.str();
      return false;
    }
  }
  return true;
}

}  // namespace armd::comedi
