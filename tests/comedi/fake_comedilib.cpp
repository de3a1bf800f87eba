// The comedilib double (see fake_comedi.hpp). Exactly the functions the rig backend and
// --check call, with the C linkage of comedilib.h.
#include <vector>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>

#include "fake_comedi.hpp"

using armd::comedi::fake::FakeCounter;
using armd::comedi::fake::FakeDevice;
using armd::comedi::fake::FakeJr3Sensor;
using armd::comedi::fake::FakeSubdevice;

// comedilib's opaque handle: the device and the copy of its ranges made at open.
struct comedi_t_struct {
  FakeDevice* device = nullptr;
  std::vector<std::vector<std::vector<comedi_range>>> ranges;  // [subdevice][channel][range]
};

namespace armd::comedi::fake {

namespace {

std::vector<std::unique_ptr<FakeDevice>>& devices() {
  static std::vector<std::unique_ptr<FakeDevice>> d;
  return d;
}
int g_open_handles = 0;
int g_errno = 0;
std::map<const comedi_calibration_t*, FakeDevice*>& calibrations() {
  static std::map<const comedi_calibration_t*, FakeDevice*> c;
  return c;
}

FakeSubdevice subdevice(int type, int channels, unsigned flags, lsampl_t maxdata,
                        const std::vector<comedi_range>& ranges) {
  FakeSubdevice s;
  s.type = type;
  s.n_channels = channels;
  s.flags = flags;
  s.maxdata.assign(static_cast<std::size_t>(channels), maxdata);
  s.ranges.assign(static_cast<std::size_t>(channels), ranges);
  return s;
}

}  // namespace

int FakeJr3Sensor::counts(int axis) {
  if (axis >= 6) return 0;
  double noise = 0.0;
  if (noise_counts > 0.0) noise = noise_counts * (2.0 * (static_cast<double>(std::rand()) / RAND_MAX) - 1.0);
  const double c = std::nearbyint((load[axis] + bias[axis] - zeroed[axis]) / full_scale[axis] * 16384.0 + noise);
  if (c > 32767.0) return 32767;
  if (c < -32768.0) return -32768;
  return static_cast<int>(c);
}

void FakeDevice::encoderPulses(int pfi, std::int64_t pulses) {
  for (FakeCounter& c : counter) {
    if (c.wired_pfi != pfi) continue;
    const unsigned select = c.clock_source & NI_GPCT_CLOCK_SRC_SELECT_MASK;
    const unsigned direction = c.mode & NI_GPCT_COUNTING_DIRECTION_MASK;
    const bool gate_free = c.gate0_set && c.gate0 == NI_GPCT_DISABLED_GATE_SELECT;
    if (!c.armed || !gate_free || select != NI_GPCT_PFI_CLOCK_SRC_BITS(static_cast<unsigned>(pfi))) {
      c.edges_lost += pulses;
      continue;
    }
    std::int64_t step = 0;
    if (direction == NI_GPCT_COUNTING_DIRECTION_HW_UP_DOWN_BITS)
      step = pulses;
    else if (direction == NI_GPCT_COUNTING_DIRECTION_UP_BITS)
      step = std::llabs(pulses);
    else if (direction == NI_GPCT_COUNTING_DIRECTION_DOWN_BITS)
      step = -std::llabs(pulses);
    else
      c.edges_lost += pulses;  // gate-controlled direction: not wired on this rig
    const std::int64_t next = static_cast<std::int64_t>(c.count) + step;
    const std::int64_t range = static_cast<std::int64_t>(kCounterMaxdata) + 1;
    if (next >= range) c.wraps_up += static_cast<std::uint64_t>(next / range);
    if (next < 0) c.wraps_down += static_cast<std::uint64_t>((-next - 1) / range + 1);
    c.count = static_cast<lsampl_t>(((next % range) + range) % range);
  }
}

double FakeDevice::aoVolts(int channel) const {
  const comedi_range& r = subdevices[1].ranges[0][0];
  return r.min + (r.max - r.min) * ao_code[channel] / (kAdcMaxdata + 1.0);  // as adcCode: 4096 levels
}

void resetDevices() {
  devices().clear();
  calibrations().clear();
  g_errno = 0;
}

FakeDevice& addPci6025e(const std::string& path) {
  auto d = std::make_unique<FakeDevice>();
  d->path = path;
  d->driver = "ni_pcimio";
  d->board = "pci-6025e";
  d->default_calibration_path = "/var/lib/comedi/calibrations/ni_pcimio_pci-6025e_comedi0";
  const std::vector<comedi_range> ai_ranges = {
      {-10.0, 10.0, UNIT_volt}, {-5.0, 5.0, UNIT_volt}, {-0.5, 0.5, UNIT_volt}, {-0.05, 0.05, UNIT_volt}};
  const std::vector<comedi_range> digital = {{0.0, 1.0, UNIT_none}};
  d->subdevices.resize(14);
  d->subdevices[0] =
      subdevice(COMEDI_SUBD_AI, 16, SDF_READABLE | SDF_DIFF | SDF_DITHER | SDF_GROUND | SDF_COMMON | SDF_OTHER,
                kAdcMaxdata, ai_ranges);
  d->subdevices[1] = subdevice(COMEDI_SUBD_AO, 2, SDF_WRITABLE | SDF_DEGLITCH | SDF_GROUND | SDF_READABLE, kAdcMaxdata,
                               {{-10.0, 10.0, UNIT_volt}});
  d->subdevices[2] = subdevice(COMEDI_SUBD_DIO, 8, SDF_READABLE | SDF_WRITABLE, 1, digital);
  d->subdevices[3] = subdevice(COMEDI_SUBD_DIO, 24, SDF_READABLE | SDF_WRITABLE, 1, digital);
  d->subdevices[4] = FakeSubdevice{};  // NI_UNUSED_SUBDEV: formerly the counters
  d->subdevices[5] = subdevice(COMEDI_SUBD_CALIB, 12, SDF_WRITABLE | SDF_INTERNAL, 0xff, {{0.0, 1.0, UNIT_none}});
  d->subdevices[6] = subdevice(COMEDI_SUBD_MEMORY, 512, SDF_READABLE | SDF_INTERNAL, 0xff, {{0.0, 1.0, UNIT_none}});
  d->subdevices[7] = subdevice(COMEDI_SUBD_DIO, 10, SDF_INTERNAL, 1, digital);
  d->subdevices[8] = FakeSubdevice{};
  d->subdevices[9] = subdevice(COMEDI_SUBD_SERIAL, 1, SDF_INTERNAL, 0xff, {{0.0, 1.0, UNIT_none}});
  d->subdevices[10] = subdevice(COMEDI_SUBD_DIO, 8, SDF_INTERNAL, 1, digital);
  for (int k : {11, 12}) {
    d->subdevices[static_cast<std::size_t>(k)] = subdevice(
        COMEDI_SUBD_COUNTER, 3, SDF_READABLE | SDF_WRITABLE | SDF_LSAMPL, kCounterMaxdata, {{0.0, 1.0, UNIT_none}});
  }
  d->subdevices[13] = subdevice(COMEDI_SUBD_COUNTER, 1, SDF_READABLE | SDF_WRITABLE, 0xf, {{0.0, 1.0, UNIT_none}});
  // The E-series dedicated counter source pins: GPCTR0_SOURCE = PFI8, GPCTR1_SOURCE = PFI3.
  d->counter[11].wired_pfi = 8;
  d->counter[12].wired_pfi = 3;
  d->ao_code[0] = d->ao_code[1] = 0;
  devices().push_back(std::move(d));
  return *devices().back();
}

FakeDevice& addJr3Pci(const std::string& path, int sensors) {
  auto d = std::make_unique<FakeDevice>();
  d->path = path;
  d->driver = "jr3_pci";
  d->board = "jr3_pci_" + std::to_string(sensors);
  d->subdevices.resize(static_cast<std::size_t>(sensors));
  for (int s = 0; s < sensors; ++s) {
    FakeSubdevice& sub = d->subdevices[static_cast<std::size_t>(s)];
    sub.type = COMEDI_SUBD_AI;
    sub.n_channels = 58;
    sub.flags = SDF_READABLE | SDF_GROUND | SDF_MAXDATA | SDF_RANGETYPE;
    sub.maxdata.assign(58, 0x7fff);
    sub.maxdata[56] = sub.maxdata[57] = 0xffff;
    sub.ranges.assign(58, {});  // filled from the sensor's state at each comedi_open
  }
  devices().push_back(std::move(d));
  return *devices().back();
}

FakeDevice* findDevice(const std::string& path) {
  for (auto& d : devices())
    if (d->path == path) return d.get();
  return nullptr;
}

int openHandles() { return g_open_handles; }

FakeDevice* findDeviceByCalibrationPath(const std::string& path) {
  for (auto& d : devices())
    if (d->calibration_file_present && d->default_calibration_path == path) return d.get();
  return nullptr;
}

}  // namespace armd::comedi::fake

// ---------------------------------------------------------------------------------------
// The comedilib functions.

namespace {

using armd::comedi::fake::kCounterMaxdata;

int fail(int err) {
  armd::comedi::fake::g_errno = err;
  return -1;
}

const FakeSubdevice* sub(comedi_t* it, unsigned s) {
  if (!it || s >= it->device->subdevices.size()) return nullptr;
  return &it->device->subdevices[s];
}

bool isCounter(comedi_t* it, unsigned s) {
  const FakeSubdevice* d = sub(it, s);
  return d && d->type == COMEDI_SUBD_COUNTER && d->n_channels == 3 && it->device->driver == "ni_pcimio";
}

// The board's converters: maxdata + 1 levels over the range, mid-scale code = 0 V (NI
// bipolar). comedilib's nominal conversion lets maxdata span the range instead, so it is
// off by up to an LSB, as on the real board without calibration.
lsampl_t adcCode(double volts, const comedi_range& r, lsampl_t maxdata) {
  const double s = std::floor((volts - r.min) / (r.max - r.min) * (static_cast<double>(maxdata) + 1.0) + 0.5);
  if (s < 0.0) return 0;
  if (s > maxdata) return maxdata;
  return static_cast<lsampl_t>(s);
}

// One instruction as the kernel runs it; 0 or a negative errno.
int execute(comedi_t* it, const comedi_insn& insn) {
  FakeDevice& d = *it->device;
  if (insn.insn == INSN_WAIT) {
    if (insn.n != 1 || insn.data[0] >= 100000) return -EINVAL;
    d.wait_ns_total += insn.data[0];
    return 0;
  }
  if (insn.subdev >= d.subdevices.size()) return -EINVAL;
  const FakeSubdevice& s = d.subdevices[insn.subdev];
  if (s.type == COMEDI_SUBD_UNUSED) return -EIO;
  if (insn.subdev < 16 && d.lock_owner[insn.subdev] && d.lock_owner[insn.subdev] != it) return -EACCES;
  const unsigned chan = CR_CHAN(insn.chanspec);
  const unsigned range = CR_RANGE(insn.chanspec);
  if (chan >= static_cast<unsigned>(s.n_channels)) return -EINVAL;
  const lsampl_t maxdata = s.maxdata[chan];

  if (d.driver == "jr3_pci") {
    if (insn.insn != INSN_READ) return -EINVAL;
    FakeJr3Sensor& sensor = d.jr3[insn.subdev];
    if (!sensor.ready()) {
      --sensor.eagain_reads;
      return -EAGAIN;
    }
    if (chan < 56 && chan % 8 == 0) ++sensor.reads;  // one per wrench read
    for (unsigned k = 0; k < insn.n; ++k) {
      if (chan < 56)
        insn.data[k] = static_cast<lsampl_t>(sensor.counts(static_cast<int>(chan % 8)) + 0x4000);
      else
        insn.data[k] = chan == 56 ? sensor.model : sensor.serial;
    }
    return 0;
  }

  switch (s.type) {
    case COMEDI_SUBD_AI: {
      if (insn.insn != INSN_READ) return -EINVAL;
      if (range >= s.ranges[chan].size()) return -EINVAL;
      const unsigned aref = CR_AREF(insn.chanspec);
      const unsigned need = aref == AREF_GROUND   ? SDF_GROUND
                            : aref == AREF_COMMON ? SDF_COMMON
                            : aref == AREF_DIFF   ? SDF_DIFF
                                                  : SDF_OTHER;
      if (!(s.flags & need)) return -EINVAL;
      for (unsigned k = 0; k < insn.n; ++k) insn.data[k] = adcCode(d.ai_volts[chan], s.ranges[chan][range], maxdata);
      return 0;
    }
    case COMEDI_SUBD_AO:
      if (range >= s.ranges[chan].size()) return -EINVAL;
      if (insn.insn == INSN_READ) {  // readback
        for (unsigned k = 0; k < insn.n; ++k) insn.data[k] = d.ao_code[chan];
        return 0;
      }
      if (insn.insn != INSN_WRITE) return -EINVAL;
      for (unsigned k = 0; k < insn.n; ++k) {
        if (insn.data[k] > maxdata) return -EINVAL;
        d.ao_code[chan] = insn.data[k];
        ++d.ao_writes[chan];
        d.ao_last_write_list[chan] = d.insnlists;
      }
      return 0;
    case COMEDI_SUBD_COUNTER: {
      FakeCounter& c = d.counter[insn.subdev];
      if (insn.insn == INSN_READ) {
        for (unsigned k = 0; k < insn.n; ++k) {
          lsampl_t v = chan == 0 ? c.count : chan == 1 ? c.load_a : c.load_b;
          if (chan == 0 && c.spike_next_read != 0) {
            v = static_cast<lsampl_t>((static_cast<std::int64_t>(v) + c.spike_next_read) & kCounterMaxdata);
            c.spike_next_read = 0;
          }
          insn.data[k] = v;
        }
        return 0;
      }
      if (insn.insn != INSN_WRITE) return -EINVAL;
      for (unsigned k = 0; k < insn.n; ++k) {
        if (insn.data[k] > maxdata) return -EINVAL;
        if (chan == 0) {
          if (c.armed) c.written_while_armed = true;
          c.count = insn.data[k];
        } else if (chan == 1) {
          c.load_a = insn.data[k];
        } else {
          c.load_b = insn.data[k];
        }
      }
      return 0;
    }
    case COMEDI_SUBD_CALIB:
      if (insn.insn != INSN_WRITE) return -EINVAL;
      return 0;
    case COMEDI_SUBD_DIO: {
      unsigned& level = d.dio_level[insn.subdev];
      const unsigned outputs = d.dio_output_mask[insn.subdev];
      auto set = [&](unsigned mask, unsigned bits) {
        const unsigned change = (level ^ bits) & mask & outputs;  // inputs ignore writes, as the driver
        for (unsigned c = 0; c < 32; ++c)
          if (change & (1u << c)) ++d.dio_transitions[insn.subdev][c];
        level ^= change;
      };
      if (insn.insn == INSN_BITS) {  // data[0] mask, data[1] bits; returns the levels in data[1]
        if (insn.n != 2 || CR_CHAN(insn.chanspec) != 0) return -EINVAL;
        set(insn.data[0], insn.data[1]);
        insn.data[1] = level;
        return 0;
      }
      if (insn.insn == INSN_READ) {
        for (unsigned k = 0; k < insn.n; ++k) insn.data[k] = (level >> chan) & 1u;
        return 0;
      }
      if (insn.insn != INSN_WRITE) return -EINVAL;
      for (unsigned k = 0; k < insn.n; ++k) set(1u << chan, insn.data[k] ? 1u << chan : 0u);
      return 0;
    }
    default:
      return -EINVAL;
  }
}

double polynomial(double x, const comedi_polynomial_t* p) {
  double sum = 0.0, term = 1.0;
  for (unsigned i = 0; i <= p->order; ++i) {
    sum += p->coefficients[i] * term;
    term *= x - p->expansion_origin;
  }
  return sum;
}

}  // namespace

extern "C" {

comedi_t* comedi_open(const char* fn) {
  FakeDevice* d = armd::comedi::fake::findDevice(fn ? fn : "");
  if (!d) {
    fail(ENOENT);
    return nullptr;
  }
  if (d->open_errno != 0) {
    fail(d->open_errno);
    return nullptr;
  }
  comedi_t* it = new comedi_t_struct;
  it->device = d;
  it->ranges.resize(d->subdevices.size());
  for (std::size_t s = 0; s < d->subdevices.size(); ++s) {
    it->ranges[s] = d->subdevices[s].ranges;
    if (d->driver == "jr3_pci") {
      // jr3_pci sets the ranges from the full scales when its initialisation completes;
      // before that they are +-1 (1000000 in comedi's micro-units).
      const FakeJr3Sensor& j = d->jr3[s];
      for (int c = 0; c < 58; ++c) {
        const int axis = c % 8;
        double max = 1.0;
        if (c >= 56) {
          it->ranges[s][static_cast<std::size_t>(c)] = {{0.0, 65535.0, UNIT_volt}};
          continue;
        }
        if (j.ready() && axis < 3)
          max = j.full_scale[axis] * 1e-3;  // fs * 1000 micro-units
        else if (j.ready() && axis < 6)
          max = j.full_scale[axis] * 1e-4;                                      // fs * 100 micro-units
        it->ranges[s][static_cast<std::size_t>(c)] = {{-max, max, UNIT_volt}};  // unit left 0 by the driver
      }
    }
  }
  ++armd::comedi::fake::g_open_handles;
  return it;
}

int comedi_close(comedi_t* it) {
  if (!it) return -1;
  for (const void*& owner : it->device->lock_owner)
    if (owner == it) owner = nullptr;
  --armd::comedi::fake::g_open_handles;
  delete it;
  return 0;
}

int comedi_errno(void) { return armd::comedi::fake::g_errno; }
const char* comedi_strerror(int errnum) { return std::strerror(errnum); }

const char* comedi_get_driver_name(comedi_t* it) { return it ? it->device->driver.c_str() : nullptr; }
const char* comedi_get_board_name(comedi_t* it) { return it ? it->device->board.c_str() : nullptr; }
int comedi_get_n_subdevices(comedi_t* it) { return it ? static_cast<int>(it->device->subdevices.size()) : -1; }

int comedi_get_subdevice_type(comedi_t* it, unsigned int s) {
  const FakeSubdevice* d = sub(it, s);
  return d ? d->type : fail(EINVAL);
}
int comedi_get_n_channels(comedi_t* it, unsigned int s) {
  const FakeSubdevice* d = sub(it, s);
  return d ? d->n_channels : fail(EINVAL);
}
int comedi_get_subdevice_flags(comedi_t* it, unsigned int s) {
  const FakeSubdevice* d = sub(it, s);
  return d ? static_cast<int>(d->flags) : fail(EINVAL);
}
lsampl_t comedi_get_maxdata(comedi_t* it, unsigned int s, unsigned int chan) {
  const FakeSubdevice* d = sub(it, s);
  if (!d || chan >= static_cast<unsigned>(d->n_channels)) return 0;
  return d->maxdata[chan];
}
int comedi_get_n_ranges(comedi_t* it, unsigned int s, unsigned int chan) {
  const FakeSubdevice* d = sub(it, s);
  if (!d || chan >= static_cast<unsigned>(d->n_channels)) return fail(EINVAL);
  return static_cast<int>(it->ranges[s][chan].size());
}
comedi_range* comedi_get_range(comedi_t* it, unsigned int s, unsigned int chan, unsigned int range) {
  const FakeSubdevice* d = sub(it, s);
  if (!d || chan >= static_cast<unsigned>(d->n_channels) || range >= it->ranges[s][chan].size()) return nullptr;
  return &it->ranges[s][chan][range];
}
int comedi_find_range(comedi_t* it, unsigned int s, unsigned int chan, unsigned int /*unit*/, double min, double max) {
  const FakeSubdevice* d = sub(it, s);
  if (!d || chan >= static_cast<unsigned>(d->n_channels)) return -1;
  int best = -1;
  for (std::size_t i = 0; i < it->ranges[s][chan].size(); ++i) {
    const comedi_range& r = it->ranges[s][chan][i];
    if (r.min > min || r.max < max) continue;  // comedilib compares the limits only, not the unit
    if (best < 0 || r.max - r.min < it->ranges[s][chan][static_cast<std::size_t>(best)].max -
                                        it->ranges[s][chan][static_cast<std::size_t>(best)].min) {
      best = static_cast<int>(i);
    }
  }
  return best;
}

int comedi_do_insnlist(comedi_t* it, comedi_insnlist* il) {
  // As the kernel does (copy_from_user at the ioctl's entry): the list's data is copied
  // first, then carried out, then the results copied back. The hook runs in between, where
  // a change to the caller's buffers no longer reaches this list. Fixed buffers: the
  // no-allocation tests run through here.
  constexpr unsigned kMaxInsns = 64, kMaxData = 64;
  static thread_local lsampl_t data[kMaxInsns][kMaxData];
  static thread_local comedi_insn insns[kMaxInsns];
  bool copied = il->n_insns <= kMaxInsns;
  for (unsigned i = 0; copied && i < il->n_insns; ++i) copied = il->insns[i].n <= kMaxData;
  for (unsigned i = 0; copied && i < il->n_insns; ++i) {
    insns[i] = il->insns[i];
    std::copy(il->insns[i].data, il->insns[i].data + il->insns[i].n, data[i]);
    insns[i].data = data[i];
  }
  if (void (*hook)() = armd::comedi::fake::insnlistHook()) hook();
  struct CopyBack {
    comedi_insnlist* il;
    bool copied;
    ~CopyBack() {
      for (unsigned i = 0; copied && i < il->n_insns; ++i) std::copy(data[i], data[i] + il->insns[i].n, il->insns[i].data);
    }
  } copy_back{il, copied};
  FakeDevice& d = *it->device;
  const std::uint64_t call = d.insnlists;  // this list's index while it runs
  int result = static_cast<int>(il->n_insns);
  for (unsigned i = 0; i < il->n_insns && result >= 0; ++i) {
    const comedi_insn& insn = copied ? insns[i] : il->insns[i];
    for (armd::comedi::fake::InjectedFault& f : d.faults) {
      if (f.count == 0 || call < f.from_list) continue;
      const bool hit =
          f.subdevice < 0 ? i == 0 : insn.subdev == static_cast<unsigned>(f.subdevice) && insn.insn != INSN_WAIT;
      if (!hit) continue;
      if (f.count > 0) --f.count;
      result = fail(f.error);  // the earlier instructions have run: all or error, not all or nothing
      break;
    }
    if (result < 0) break;
    const int r = execute(it, insn);
    if (r < 0) result = fail(-r);
  }
  ++d.insnlists;
  return result;
}

int comedi_dio_config(comedi_t* it, unsigned int s, unsigned int chan, unsigned int dir) {
  const FakeSubdevice* x = sub(it, s);
  if (!x || s >= 16 || x->type != COMEDI_SUBD_DIO || chan >= static_cast<unsigned>(x->n_channels)) return fail(EINVAL);
  if (it->device->lock_owner[s] && it->device->lock_owner[s] != it) return fail(EACCES);
  unsigned& mask = it->device->dio_output_mask[s];
  mask = dir == COMEDI_OUTPUT ? mask | (1u << chan) : mask & ~(1u << chan);
  return 1;
}

int comedi_dio_read(comedi_t* it, unsigned int s, unsigned int chan, unsigned int* bit) {
  comedi_insn insn{};
  lsampl_t data = 0;
  insn.insn = INSN_READ;
  insn.n = 1;
  insn.data = &data;
  insn.subdev = s;
  insn.chanspec = CR_PACK(chan, 0, 0);
  const int r = execute(it, insn);
  if (r < 0) return fail(-r);
  *bit = data;
  return 1;
}

int comedi_dio_write(comedi_t* it, unsigned int s, unsigned int chan, unsigned int bit) {
  comedi_insn insn{};
  lsampl_t data = bit ? 1 : 0;
  insn.insn = INSN_WRITE;
  insn.n = 1;
  insn.data = &data;
  insn.subdev = s;
  insn.chanspec = CR_PACK(chan, 0, 0);
  const int r = execute(it, insn);
  return r < 0 ? fail(-r) : 1;
}

int comedi_lock(comedi_t* it, unsigned int s) {
  if (!sub(it, s) || s >= 16) return fail(EINVAL);
  const void*& owner = it->device->lock_owner[s];
  if (owner && owner != it) return fail(EBUSY);
  owner = it;
  return 0;
}
int comedi_unlock(comedi_t* it, unsigned int s) {
  if (!sub(it, s) || s >= 16) return fail(EINVAL);
  const void*& owner = it->device->lock_owner[s];
  if (owner != it) return fail(EACCES);
  owner = nullptr;
  return 0;
}

int comedi_data_write(comedi_t* it, unsigned int s, unsigned int chan, unsigned int range, unsigned int aref,
                      lsampl_t data) {
  comedi_insn insn{};
  insn.insn = INSN_WRITE;
  insn.n = 1;
  insn.data = &data;
  insn.subdev = s;
  insn.chanspec = CR_PACK(chan, range, aref);
  const int r = execute(it, insn);
  return r < 0 ? fail(-r) : 1;
}

double comedi_to_phys(lsampl_t data, comedi_range* rng, lsampl_t maxdata) {
  if (!rng || !maxdata) return NAN;
  if (data == 0 || data == maxdata) return NAN;  // the default COMEDI_OOR_NAN
  return rng->min + static_cast<double>(data) / maxdata * (rng->max - rng->min);
}
lsampl_t comedi_from_phys(double data, comedi_range* rng, lsampl_t maxdata) {
  if (!rng || !maxdata) return 0;
  const double s = (data - rng->min) / (rng->max - rng->min) * maxdata;
  if (s < 0) return 0;
  if (s > maxdata) return maxdata;
  return static_cast<lsampl_t>(std::floor(s + 0.5));
}

// INSN_CONFIG wrappers on ni_tio counters (E-series variant).
int comedi_reset(comedi_t* it, unsigned s) {
  if (!isCounter(it, s)) return fail(EINVAL);
  FakeCounter& c = it->device->counter[s];
  c.count = 0;  // ni_tio_reset_count_and_disarm
  c.armed = false;
  ++c.resets;
  return 0;
}
int comedi_set_gate_source(comedi_t* it, unsigned s, unsigned channel, unsigned gate_index, unsigned gate_source) {
  if (!isCounter(it, s) || channel != 0) return fail(EINVAL);
  if (gate_index != 0) return fail(EINVAL);  // no second gate on E-series
  FakeCounter& c = it->device->counter[s];
  c.gate0 = gate_source;
  c.gate0_set = true;
  return 0;
}
int comedi_set_clock_source(comedi_t* it, unsigned s, unsigned channel, unsigned clock, unsigned /*period_ns*/) {
  if (!isCounter(it, s) || channel != 0) return fail(EINVAL);
  const unsigned select = clock & NI_GPCT_CLOCK_SRC_SELECT_MASK;
  const bool pfi = select >= NI_GPCT_PFI_CLOCK_SRC_BITS(0) && select < NI_GPCT_PFI_CLOCK_SRC_BITS(10);
  if (!pfi && select > NI_GPCT_NEXT_TC_CLOCK_SRC_BITS) return fail(EINVAL);
  it->device->counter[s].clock_source = clock;
  return 0;
}
int comedi_set_counter_mode(comedi_t* it, unsigned s, unsigned channel, unsigned mode_bits) {
  if (!isCounter(it, s) || channel != 0) return fail(EINVAL);
  FakeCounter& c = it->device->counter[s];
  // E-series has no counting-mode registers: the quadrature bits are dropped silently.
  c.quadrature_requested = (mode_bits & NI_GPCT_COUNTING_MODE_MASK) != NI_GPCT_COUNTING_MODE_NORMAL_BITS;
  c.mode = mode_bits & ~static_cast<unsigned>(NI_GPCT_COUNTING_MODE_MASK);
  return 0;
}
int comedi_arm(comedi_t* it, unsigned s, unsigned source) {
  if (!isCounter(it, s)) return fail(EINVAL);
  if (source != NI_GPCT_ARM_IMMEDIATE && source != NI_GPCT_ARM_PAIRED_IMMEDIATE) return fail(EINVAL);
  it->device->counter[s].armed = true;
  return 0;
}

// Calibration.
char* comedi_get_default_calibration_path(comedi_t* it) {
  if (!it || it->device->default_calibration_path.empty()) return nullptr;
  return strdup(it->device->default_calibration_path.c_str());
}
comedi_calibration_t* comedi_parse_calibration_file(const char* path) {
  FakeDevice* d = armd::comedi::fake::findDeviceByCalibrationPath(path ? path : "");
  if (!d) {
    fail(ENOENT);
    return nullptr;
  }
  auto* c = static_cast<comedi_calibration_t*>(std::calloc(1, sizeof(comedi_calibration_t)));
  armd::comedi::fake::calibrations()[c] = d;
  return c;
}
void comedi_cleanup_calibration(comedi_calibration_t* calibration) {
  armd::comedi::fake::calibrations().erase(calibration);
  std::free(calibration);
}
int comedi_apply_parsed_calibration(comedi_t* it, unsigned int s, unsigned int, unsigned int, unsigned int,
                                    const comedi_calibration_t* calibration) {
  if (!it || !calibration || !sub(it, s)) return fail(EINVAL);
  ++it->device->calibrations_applied;
  return 0;
}
int comedi_get_softcal_converter(unsigned subdevice, unsigned, unsigned, enum comedi_conversion_direction direction,
                                 const comedi_calibration_t* calibration, comedi_polynomial_t* polynomial) {
  auto found = armd::comedi::fake::calibrations().find(calibration);
  if (found == armd::comedi::fake::calibrations().end()) return fail(EINVAL);
  const FakeDevice& d = *found->second;
  const comedi_polynomial_t& p = subdevice == 0 ? d.softcal_ai : d.softcal_ao;
  if (p.order == 0 && p.coefficients[1] == 0.0) return fail(EINVAL);
  (void)direction;
  *polynomial = p;
  return 0;
}
int comedi_get_hardcal_converter(comedi_t* it, unsigned s, unsigned chan, unsigned range,
                                 enum comedi_conversion_direction direction, comedi_polynomial_t* polynomial) {
  const comedi_range* r = comedi_get_range(it, s, chan, range);
  const lsampl_t maxdata = comedi_get_maxdata(it, s, chan);
  if (!r || maxdata == 0) return fail(EINVAL);
  *polynomial = comedi_polynomial_t{};
  polynomial->order = 1;
  if (direction == COMEDI_TO_PHYSICAL) {
    polynomial->expansion_origin = 0.0;
    polynomial->coefficients[0] = r->min;
    polynomial->coefficients[1] = (r->max - r->min) / maxdata;
  } else {
    polynomial->expansion_origin = r->min;
    polynomial->coefficients[0] = 0.0;
    polynomial->coefficients[1] = maxdata / (r->max - r->min);
  }
  return 0;
}
double comedi_to_physical(lsampl_t data, const comedi_polynomial_t* p) { return polynomial(data, p); }
lsampl_t comedi_from_physical(double data, const comedi_polynomial_t* p) {
  return static_cast<lsampl_t>(static_cast<long long>(std::nearbyint(polynomial(data, p))));
}

}  // extern "C"
