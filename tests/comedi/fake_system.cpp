// The fake system calls: the jr3pci-linux module behind /dev/jr3 and the virtual clock.
#include <atomic>
#include <sys/ioctl.h>

#include <cerrno>
#include <cstring>

#include "fake_comedi.hpp"

namespace armd::comedi::fake {

namespace {

constexpr int kJr3Fd = 42;
double g_time_s = 0.0;

// The module's own request table, written out as jr3pci-ioctl.h defines it (the
// backend's numbering code is tested against this, so it is not reused here).
struct ModuleRequest {
  int sensor = -1;
  int what = -1;  // 0 reset, 1..7 filter0..6, 8 zero offsets, 9 get full scales
};

ModuleRequest decode(const FakeJr3Module& m, unsigned long request) {
  const int per_sensor = m.built_with == Jr3IoctlNumbering::kUc3m2017 ? 11 : 10;
  const int max_sensors = m.built_with == Jr3IoctlNumbering::kUc3m2017 ? 4 : 2;
  for (int s = 0; s < max_sensors; ++s) {
    const int base = s * per_sensor;
    if (request == static_cast<unsigned long>(_IO('k', base))) return {s, 0};
    for (int f = 0; f < 7; ++f) {
      if (request == static_cast<unsigned long>(_IOR('k', base + 1 + f, int[6]))) return {s, 1 + f};
    }
    if (request == static_cast<unsigned long>(_IO('k', base + 8))) return {s, 8};
    if (request == static_cast<unsigned long>(_IOR('k', base + 9, int[8]))) return {s, 9};
  }
  return {};
}

int fakeOpen(const char* path, int /*flags*/) {
  FakeJr3Module& m = jr3Module();
  if (!m.loaded || m.path != path) {
    errno = ENOENT;
    return -1;
  }
  if (m.open_errno != 0) {
    errno = m.open_errno;
    return -1;
  }
  ++m.open_fds;
  return kJr3Fd;
}

int fakeClose(int fd) {
  if (fd != kJr3Fd) {
    errno = EBADF;
    return -1;
  }
  --jr3Module().open_fds;
  return 0;
}

int fakeIoctl(int fd, unsigned long request, void* arg) {
  FakeJr3Module& m = jr3Module();
  if (fd != kJr3Fd) {
    errno = EBADF;
    return -1;
  }
  const std::uint64_t call = m.ioctls++;
  const ModuleRequest r = decode(m, request);
  if (r.sensor < 0) {
    errno = ENOTTY;
    return -1;
  }
  if (r.sensor >= m.sensors) {  // the module returns -1 for sensors its build lacks: -EPERM
    errno = EPERM;
    return -1;
  }
  FakeJr3Sensor& s = m.sensor[r.sensor];
  if (r.what >= 1 && r.what <= 7) {
    if (call >= m.fail_reads_from) {
      errno = EIO;
      return -1;
    }
    int* out = static_cast<int*>(arg);
    for (int a = 0; a < 6; ++a) out[a] = s.counts(a);
    ++s.reads;
    return 0;
  }
  if (r.what == 8) {
    for (int a = 0; a < 6; ++a) s.zeroed[a] = s.load[a] + s.bias[a];
    ++m.zero_offsets_calls;
    return 0;
  }
  if (r.what == 9) {
    int* out = static_cast<int*>(arg);
    for (int a = 0; a < 6; ++a) out[a] = s.full_scale[a];
    out[6] = out[7] = 0;
    return 0;
  }
  return 0;  // reset
}

void (*g_sleep_hook)(double) = nullptr;

double fakeMonotonicS() { return g_time_s; }
void fakeSleepS(double seconds) {
  if (seconds > 0.0) g_time_s += seconds;
  if (g_sleep_hook) g_sleep_hook(g_time_s);
}

}  // namespace

FakeJr3Module& jr3Module() {
  static FakeJr3Module m;
  return m;
}

double virtualTimeS() { return g_time_s; }
void setVirtualTimeS(double t_s) { g_time_s = t_s; }
void setSleepHook(void (*hook)(double t_s)) { g_sleep_hook = hook; }
namespace {
std::atomic<void (*)()> g_insnlist_hook{nullptr};
}  // namespace
void setInsnlistHook(void (*hook)()) { g_insnlist_hook = hook; }
void (*insnlistHook())() { return g_insnlist_hook.load(); }

SystemCalls fakeSystemCalls() {
  SystemCalls s;
  s.open = fakeOpen;
  s.close = fakeClose;
  s.ioctl = fakeIoctl;
  s.monotonic_s = fakeMonotonicS;
  s.sleep_s = fakeSleepS;
  return s;
}

}  // namespace armd::comedi::fake
