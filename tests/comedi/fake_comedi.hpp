// A test double of the comedilib functions the rig backend calls, linked into the test
// binaries instead of libcomedi (fake_comedilib.cpp), plus the JR3 ioctl module and the
// virtual clock behind a fake SystemCalls table (fake_system.cpp).
//
// It emulates, as the kernel drivers and comedilib behave (hardware_api.md):
//   - an NI PCI-6025E under ni_pcimio: 14 subdevices; AI 16 ch, 12-bit, ranges +-10, +-5,
//     +-0.5, +-0.05 V; AO 2 ch, 12-bit, +-10 V (converters of 4096 levels over the range,
//     code 2048 = 0 V, as the board's); 24-bit counters on 11/12 (3 channels) that
//     count LS7184 clock pulses from the PFI line they are wired to, with the direction
//     from the UP_DOWN pin, wrapping both ways; E-series limits (quadrature modes ignored,
//     no gate 1, no hardware arm); subdevice 4 unused.
//   - comedi_do_insnlist: instructions run in order; the first failing one stops the
//     list and the call returns -1 with its errno, the earlier ones having taken effect.
//     INSN_WRITE > maxdata and INSN_WAIT >= 100 us are EINVAL. Injected faults.
//   - comedilib's cached ranges: comedi_open copies them; comedi_get_range points into
//     that copy until comedi_close (so a jr3_pci opened too early shows placeholder ranges).
//   - a jr3_pci card: one 58-channel AI subdevice per sensor, filter * 8 + axis, data =
//     s16 + 0x4000, per-channel ranges from the full scales, EAGAIN while starting.
//   - jr3pci-linux's ioctls on /dev/jr3 with either numbering.
#pragma once

#include <comedilib.h>

#include <cstdint>
#include <string>
#include <vector>

#include "comedi/comedi_settings.hpp"
#include "comedi/system_calls.hpp"

namespace armd::comedi::fake {

constexpr lsampl_t kAdcMaxdata = 0x0fff;
constexpr lsampl_t kCounterMaxdata = 0x00ffffff;

struct FakeSubdevice {
  int type = COMEDI_SUBD_UNUSED;
  int n_channels = 0;
  unsigned flags = 0;
  std::vector<lsampl_t> maxdata;                  // per channel
  std::vector<std::vector<comedi_range>> ranges;  // per channel
};

// An ni_tio counter of an E-series board.
struct FakeCounter {
  lsampl_t count = 0;
  lsampl_t load_a = 0, load_b = 0;
  bool armed = false;
  int resets = 0;
  unsigned clock_source = NI_GPCT_TIMEBASE_1_CLOCK_SRC_BITS;  // after ni_tio_init_counter
  unsigned gate0 = 0;
  bool gate0_set = false;
  unsigned mode = 0;
  int wired_pfi = -1;                 // the PFI line the LS7184 CLK output is wired to
  bool written_while_armed = false;   // "unsafe if counter is armed" (ni_tio.c)
  bool quadrature_requested = false;  // ignored on E-series, as in ni_tio
  std::uint64_t wraps_up = 0, wraps_down = 0;
  std::int64_t edges_lost = 0;       // pulses that arrived while it would not count
  std::int64_t spike_next_read = 0;  // added to the next INSN_READ only (a glitch)
};

// What one JR3 sensor sees: loads in the sensor's own units (N, dN m), its electronic
// zero offset, and the offsets the driver's ZEROOFFS removed.
struct FakeJr3Sensor {
  int full_scale[6] = {445, 445, 890, 447, 447, 447};  // a 100M40A-like metric sensor: N, dN m
  double load[6] = {0, 0, 0, 0, 0, 0};
  double bias[6] = {0, 0, 0, 0, 0, 0};
  double zeroed[6] = {0, 0, 0, 0, 0, 0};
  double noise_counts = 0.0;  // uniform +-noise on every read
  unsigned model = 1234, serial = 5678;
  int eagain_reads = 0;  // reads answered EAGAIN before the card is ready
  std::uint64_t reads = 0;
  int counts(int axis);  // what the DSP's filter block holds now
  bool ready() const { return eagain_reads <= 0; }
};

struct InjectedFault {
  int subdevice = -1;  // an instruction on this subdevice (-1: the first instruction)
  int error = EIO;
  std::uint64_t from_list = 0;  // from this comedi_do_insnlist call of the device on (0-based)
  int count = 1;                // lists that fail (-1: every one)
};

class FakeDevice {
 public:
  std::string path;
  std::string driver, board;
  int open_errno = 0;  // comedi_open fails with this errno
  std::vector<FakeSubdevice> subdevices;

  // 6025E state.
  double ai_volts[16] = {};  // what is on the AI pins
  lsampl_t ao_code[2] = {0, 0};
  std::uint64_t ao_writes[2] = {0, 0};
  std::uint64_t ao_last_write_list[2] = {0, 0};  // index of the insnlist that wrote last (data_write: lists so far)
  FakeCounter counter[16];
  std::uint64_t wait_ns_total = 0;

  // DIO subdevices (as ni_mio_common's DIO port: every line an input until configured):
  // per subdevice the output mask, the level of every line (inputs: what is on the pin),
  // and per line the transitions the outputs made.
  unsigned dio_output_mask[16] = {};
  unsigned dio_level[16] = {};
  std::uint64_t dio_transitions[16][32] = {};

  // JR3 state (jr3_pci): sensor k is subdevice k.
  FakeJr3Sensor jr3[4];

  // Calibration.
  std::string default_calibration_path;
  bool calibration_file_present = false;
  int calibrations_applied = 0;
  comedi_polynomial_t softcal_ai = {};  // used when AI is flagged SDF_SOFT_CALIBRATED
  comedi_polynomial_t softcal_ao = {};

  // Locks: the handle that holds each subdevice's lock (nullptr: free; any other
  // non-null value: another program).
  const void* lock_owner[16] = {};

  std::uint64_t insnlists = 0;  // comedi_do_insnlist calls
  std::vector<InjectedFault> faults;

  // LS7184 pulses on the PFI line `pfi`; the sign is the UP_DOWN pin (+ up).
  void encoderPulses(int pfi, std::int64_t pulses);
  double aoVolts(int channel) const;
  lsampl_t zeroCode() const { return 2048; }  // 0 V on +-10 V, 12 bit (comedi_from_phys rounding)
};

// The device registry of the double.
void resetDevices();
FakeDevice& addPci6025e(const std::string& path = "/dev/comedi0");
FakeDevice& addJr3Pci(const std::string& path = "/dev/comedi1", int sensors = 1);
FakeDevice* findDevice(const std::string& path);
int openHandles();  // comedi_t handles not closed yet
FakeDevice* findDeviceByCalibrationPath(const std::string& path);

// The jr3pci-linux module behind the fake /dev/jr3 and the virtual clock.
struct FakeJr3Module {
  bool loaded = true;
  std::string path = "/dev/jr3";
  int open_errno = 0;
  Jr3IoctlNumbering built_with = Jr3IoctlNumbering::kPratsV03;
  int sensors = 2;  // 0x3112 build: 2 sensors
  FakeJr3Sensor sensor[4];
  int open_fds = 0;
  std::uint64_t ioctls = 0;
  std::uint64_t fail_reads_from = UINT64_MAX;  // FILTER ioctls fail (EIO) from this call on
  int zero_offsets_calls = 0;
};
FakeJr3Module& jr3Module();

double virtualTimeS();
void setVirtualTimeS(double t_s);
void setSleepHook(void (*hook)(double t_s));  // called after every sleep with the new time (nullptr: none)
// Called at the start of every comedi_do_insnlist, before any instruction is carried out
// (nullptr: none): a test can stop the control thread there, after its checks.
void setInsnlistHook(void (*hook)());
void (*insnlistHook())();
SystemCalls fakeSystemCalls();  // fake /dev/jr3 and the virtual clock; sleep advances it

}  // namespace armd::comedi::fake
