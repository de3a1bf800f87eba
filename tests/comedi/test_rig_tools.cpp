// The rig's identity checks, the PFI check, the heartbeat, `armd zero` and `armd probe`,
// against the comedilib double (docs/rig.md).
#include <gtest/gtest.h>

#include <cmath>
#include <chrono>
#include <thread>
#include <atomic>
#include <memory>

#include "comedi/rig_tools.hpp"
#include "comedi_test_support.hpp"

namespace armd::comedi {
namespace {

class RigToolsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fake::resetDevices();
    fake::setVirtualTimeS(100.0);
    fake::setSleepHook(nullptr);
  }
  void TearDown() override {
    fake::setSleepHook(nullptr);
    EXPECT_EQ(fake::openHandles(), 0);
  }
  ComediSettings settings(const std::vector<std::string>& overrides = {}) {
    return test::loadSettings(&loaded_, overrides);
  }
  LoadedConfig loaded_;
};

TEST_F(RigToolsTest, AnotherBoardAtTheDeviceIsRefusedNamingWhatWasFoundAndWhatWasExpected) {
  // jr3_pci attached first: /dev/comedi0 is the JR3.
  fake::addJr3Pci("/dev/comedi0");
  std::string error;
  EXPECT_FALSE(openComediBackend(settings(), fake::fakeSystemCalls(), &error));
  EXPECT_NE(error.find("found driver jr3_pci, board jr3_pci_1"), std::string::npos) << error;
  EXPECT_NE(error.find("expected driver ni_pcimio, board pci-6025e"), std::string::npos) << error;

  // The right driver, another board of the family (a 6024E has no 8255 and other ranges).
  fake::resetDevices();
  fake::FakeDevice& other = fake::addPci6025e();
  other.board = "pci-6024e";
  other.ao_code[0] = 3000;
  EXPECT_FALSE(openComediBackend(settings(), fake::fakeSystemCalls(), &error));
  EXPECT_NE(error.find("found driver ni_pcimio, board pci-6024e; expected driver ni_pcimio, board pci-6025e"),
            std::string::npos)
      << error;
  EXPECT_EQ(other.ao_code[0], 3000u);  // refused before anything was written
  EXPECT_EQ(other.ao_writes[0] + other.ao_writes[1], 0u);

  // A board the configuration names is accepted.
  EXPECT_TRUE(openComediBackend(settings({"hal.comedi.board=pci-6024e"}), fake::fakeSystemCalls(), &error)) << error;
}

TEST_F(RigToolsTest, ClockPfiBeyondTheBoardsTenPfiLinesIsRefused) {
  fake::FakeDevice& daq = fake::addPci6025e();
  std::string error;
  // 0..15 passes the reader (M-series boards have 16); the 6025E's PFI subdevice has 10.
  EXPECT_FALSE(openComediBackend(settings({"hal.comedi.joint1.counter.clock_pfi=12"}), fake::fakeSystemCalls(), &error));
  EXPECT_NE(error.find("clock_pfi 12, but the pci-6025e has PFI0..PFI9 (subdevice 7 has 10 lines"), std::string::npos)
      << error;
  EXPECT_EQ(daq.counter[12].resets, 0);  // nothing configured
  EXPECT_TRUE(openComediBackend(settings({"hal.comedi.joint1.counter.clock_pfi=9"}), fake::fakeSystemCalls(), &error))
      << error;
}

TEST_F(RigToolsTest, ZeroWritesZeroVoltsToEveryAnalogueOutput) {
  fake::FakeDevice& daq = fake::addPci6025e();
  daq.ao_code[0] = 3500;  // a killed run left both drives commanded
  daq.ao_code[1] = 600;
  std::vector<std::string> lines;
  std::string error;
  ASSERT_TRUE(zeroAllOutputs(settings(), &lines, &error)) << error;
  EXPECT_EQ(daq.ao_code[0], daq.zeroCode());
  EXPECT_EQ(daq.ao_code[1], daq.zeroCode());
  EXPECT_NEAR(daq.aoVolts(0), 0.0, 20.0 / 4096);
  EXPECT_NEAR(daq.aoVolts(1), 0.0, 20.0 / 4096);
  EXPECT_EQ(daq.ao_writes[0], 1u);
  EXPECT_EQ(daq.ao_writes[1], 1u);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "AO subdevice 1 channel 0: 0 V (code 2048, nominal)");  // no calibration file
}

// Issue 18: where a calibration exists, the zero is the calibrated one: the caldacs are set
// from the file (hardware-calibrated E series), or the file's polynomial gives the code
// (software-calibrated); before, the nominal code was written either way.
TEST_F(RigToolsTest, ZeroWritesTheCalibratedZeroWhereACalibrationExists) {
  fake::FakeDevice& daq = fake::addPci6025e();
  daq.calibration_file_present = true;
  std::vector<std::string> lines;
  std::string error;
  ASSERT_TRUE(zeroAllOutputs(settings(), &lines, &error)) << error;
  EXPECT_EQ(daq.calibrations_applied, 2);  // both AO channels
  EXPECT_EQ(lines[0], "AO subdevice 1 channel 0: 0 V (code 2048, calibrated)");
  // Software-calibrated AO with 4 mV of offset in the file: the code that gives 0 V.
  daq.subdevices[1].flags |= SDF_SOFT_CALIBRATED;
  daq.softcal_ao.order = 1;
  daq.softcal_ao.expansion_origin = -0.004;  // code = (v + 0.004) x 4095 / 20 + 0
  daq.softcal_ao.coefficients[0] = 2047.5;
  daq.softcal_ao.coefficients[1] = 4095.0 / 20.0;
  lines.clear();
  ASSERT_TRUE(zeroAllOutputs(settings(), &lines, &error)) << error;
  EXPECT_EQ(daq.ao_code[0], 2048u);  // nearbyint(2047.5 + 0.004 x 204.75) = 2048
  EXPECT_NE(lines[0].find("calibrated"), std::string::npos) << lines[0];
}

TEST_F(RigToolsTest, ZeroRefusesAnotherBoardAndSaysWhenARunningArmdHoldsTheOutputs) {
  fake::FakeDevice& daq = fake::addPci6025e();
  daq.driver = "ni_atmio";
  daq.ao_code[0] = 3500;
  std::vector<std::string> lines;
  std::string error;
  EXPECT_FALSE(zeroAllOutputs(settings(), &lines, &error));
  EXPECT_NE(error.find("found driver ni_atmio, board pci-6025e; expected driver ni_pcimio, board pci-6025e"),
            std::string::npos)
      << error;
  EXPECT_EQ(daq.ao_code[0], 3500u);
  daq.driver = "ni_pcimio";
  static int other_program;
  daq.lock_owner[1] = &other_program;
  EXPECT_FALSE(zeroAllOutputs(settings(), &lines, &error));
  EXPECT_NE(error.find("is armd still running?"), std::string::npos) << error;
}

TEST_F(RigToolsTest, HeartbeatTogglesOncePerCycleAndGoesLowOnZero) {
  fake::FakeDevice& daq = fake::addPci6025e();
  std::string error;
  auto backend = openComediBackend(settings({"hal.comedi.heartbeat.enabled=true", "hal.comedi.heartbeat.channel=0"}),
                                   fake::fakeSystemCalls(), &error);
  ASSERT_TRUE(backend) << error;
  EXPECT_EQ(daq.dio_output_mask[2], 1u);
  const std::uint64_t before = daq.dio_transitions[2][0];
  RawInputs in;
  for (int k = 0; k < 100; ++k) {
    ASSERT_TRUE(backend->read(in).ok);
    ASSERT_TRUE(backend->write(Vec2(0.5, -0.5)).ok);
  }
  EXPECT_EQ(daq.dio_transitions[2][0] - before, 100u);  // one edge per cycle: 1.5 kHz square wave at 3 kHz
  backend->writeZero();
  EXPECT_EQ(daq.dio_level[2] & 1u, 0u);
  // A failing cycle list does not toggle it: the watchdog sees the stall.
  const std::uint64_t at_fault = daq.dio_transitions[2][0];
  daq.faults.push_back({11, EIO, daq.insnlists, -1});
  for (int k = 0; k < 10; ++k) EXPECT_FALSE(backend->read(in).ok);
  EXPECT_EQ(daq.dio_transitions[2][0], at_fault);
  // The heartbeat may not sit on an up/down line.
  EXPECT_THROW(settings({"hal.comedi.heartbeat.enabled=true", "hal.comedi.heartbeat.channel=7"}), ConfigError);
}

TEST_F(RigToolsTest, OnceTheFatalHandlerHasZeroedNoCommandReachesTheDacAgain) {
  EXPECT_EXIT(
      {
        fake::FakeDevice& daq = fake::addPci6025e();
        std::string error;
        auto backend = openComediBackend(settings({"hal.comedi.heartbeat.enabled=true"}), fake::fakeSystemCalls(), &error);
        RawInputs in;
        backend->write(Vec2(2.0, -2.0));  // computed before the crash ...
        blockOutputs();                    // ... the handler zeroes (flag first) ...
        backend->writeZero();
        const std::uint64_t edges = daq.dio_transitions[2][0];
        backend->read(in);                 // ... and the control thread's next list
        backend->write(Vec2(2.0, -2.0));
        backend->read(in);
        const bool ok = daq.ao_code[0] == daq.zeroCode() && daq.ao_code[1] == daq.zeroCode() &&
                        daq.dio_transitions[2][0] == edges;  // and the heartbeat stopped
        std::exit(ok ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

// The probe: the operator turns joint 1 by 90 deg in +q and back, joint 2 by 90 deg.
struct HandMotion {
  static inline fake::FakeDevice* daq = nullptr;
  static inline double start_s = 0.0;
  static inline double counts_per_rad[kJoints] = {0.0, 0.0};
  static inline bool up_down_wired = true;      // the LS7184 U/D output reaches the counter
  static inline std::int64_t done[kJoints] = {0, 0};  // the hand's position [counts]
  static void at(double t_s) {
    const double t = t_s - start_s;
    for (int i = 0; i < kJoints; ++i) {
      // 0..4 s: +90 deg (raised cosine), 4..8 s: back; joint 2 a second later.
      const double u = std::clamp((t - i) / 8.0, 0.0, 1.0);
      const double angle = 0.5 * M_PI * 0.5 * (1.0 - std::cos(2.0 * M_PI * u));
      const auto target = static_cast<std::int64_t>(std::floor(angle * counts_per_rad[i]));
      const std::int64_t step = target - done[i];
      const int pfi = test::kEncoderPfi[i];
      const unsigned line = i == 0 ? 7u : 6u;
      if (step != 0) {
        if (step > 0) daq->dio_level[2] |= 1u << line; else daq->dio_level[2] &= ~(1u << line);
        daq->encoderPulses(pfi, up_down_wired ? step : std::abs(step));
      }
      done[i] = target;
    }
  }
};

// Issue 18: the control thread stopped between its check of outputsBlocked() and its
// instruction list (the double's insnlist hook) while the fatal handler zeroes. Its stored
// command goes out after that zero; the handler's wait for the acknowledgement (none comes:
// the thread never runs another cycle) and its second zero put the outputs back at 0 V.
// Before: one zero, and the stale 2 V stayed.
std::atomic<int> g_hook_state{0};  // 1: the control thread is held in the hook; 2: let it go
void holdInTheInsnlist() {
  int expected = 0;
  if (!g_hook_state.compare_exchange_strong(expected, 1)) return;  // only the first list
  while (g_hook_state.load() != 2) std::this_thread::yield();
}

TEST_F(RigToolsTest, AStoredCommandThatGoesOutAfterTheFatalZeroIsZeroedAgain) {
  EXPECT_EXIT(
      {
        fake::FakeDevice& daq = fake::addPci6025e();
        std::string error;
        auto backend = openComediBackend(settings(), fake::fakeSystemCalls(), &error);
        if (!backend) std::exit(2);
        backend->write(Vec2(2.0, -2.0));  // the command of this cycle, stored for the next list
        fake::setInsnlistHook(holdInTheInsnlist);
        std::thread control([&] {
          RawInputs in;
          backend->read(in);  // checked outputsBlocked() (false), then held: then the stale list
        });
        while (g_hook_state.load() != 1) std::this_thread::yield();
        // The handler with a long wait, so that a loaded machine cannot make it give up
        // before the held list has run (its 20 ms in armd: a list is microseconds).
        const std::uint64_t lists = daq.insnlists;  // the held list has not counted yet
        std::thread handler([&] { emergencyZero(backend.get(), 2.0); });
        while (static_cast<volatile std::uint64_t&>(daq.insnlists) == lists) std::this_thread::yield();
        const bool zero_first = daq.ao_code[0] == daq.zeroCode();  // the handler's first zero is out
        g_hook_state = 2;
        control.join();  // its list wrote the stale command after the zero
        const bool stale = daq.ao_code[0] != daq.zeroCode();
        handler.join();
        fake::setInsnlistHook(nullptr);
        const bool ok = zero_first && stale && daq.ao_code[0] == daq.zeroCode() && daq.ao_code[1] == daq.zeroCode();
        std::exit(ok ? 0 : 10 + (zero_first ? 1 : 0) + (stale ? 2 : 0) + (daq.ao_code[0] == daq.zeroCode() ? 4 : 0));
      },
      ::testing::ExitedWithCode(0), "");
}

TEST_F(RigToolsTest, ProbeFindsDirectionAndCountsPerRadianPlausibleOnAGoodRig) {
  fake::FakeDevice& daq = fake::addPci6025e();
  const ComediSettings s = settings();
  ProbeSettings probe;
  probe.duration_s = 12.0;
  for (int i = 0; i < kJoints; ++i) {
    probe.rad_per_count[i] = loaded_.config.arm.drive[i].radPerCount();
    HandMotion::counts_per_rad[i] = 1.0 / probe.rad_per_count[i];
    HandMotion::done[i] = 0;
  }
  HandMotion::daq = &daq;
  HandMotion::start_s = fake::virtualTimeS();
  HandMotion::up_down_wired = true;
  fake::setSleepHook(&HandMotion::at);
  JointProbeResult r[kJoints];
  std::string error;
  ASSERT_TRUE(probeJoints(s, probe, fake::fakeSystemCalls(), r, nullptr, nullptr, &error)) << error;
  for (int i = 0; i < kJoints; ++i) {
    EXPECT_TRUE(r[i].moved) << i;
    EXPECT_TRUE(r[i].direction_ok) << r[i].verdict[0];
    EXPECT_TRUE(r[i].scale_ok) << r[i].verdict.back();
    EXPECT_NEAR(r[i].excursion_deg, 90.0, 0.01);
    EXPECT_EQ(r[i].first_move, 1);
    EXPECT_NEAR(r[i].counts_per_rad_measured, HandMotion::counts_per_rad[i], 2.0);
  }
  EXPECT_NE(r[0].verdict[0].find("direction plausible"), std::string::npos) << r[0].verdict[0];
  EXPECT_EQ(daq.ao_code[0], daq.zeroCode());  // the outputs stayed at 0 V throughout
  EXPECT_EQ(daq.ao_code[1], daq.zeroCode());
}

TEST_F(RigToolsTest, ProbeSaysSoWhenTheUpDownLineDoesNotReachTheCounterOrTheScaleIsWrong) {
  fake::FakeDevice& daq = fake::addPci6025e();
  // The configuration claims half the real encoder resolution: 180 deg for a 90 deg turn.
  const ComediSettings s = settings({"arm.encoder_counts_per_motor_rev=[18000, 36000]"});
  ProbeSettings probe;
  probe.duration_s = 12.0;
  for (int i = 0; i < kJoints; ++i) {
    probe.rad_per_count[i] = loaded_.config.arm.drive[i].radPerCount();
    HandMotion::done[i] = 0;
  }
  HandMotion::counts_per_rad[0] = 2.0 / probe.rad_per_count[0];  // the real encoder
  HandMotion::counts_per_rad[1] = 1.0 / probe.rad_per_count[1];
  HandMotion::daq = &daq;
  HandMotion::start_s = fake::virtualTimeS();
  HandMotion::up_down_wired = false;
  fake::setSleepHook(&HandMotion::at);
  JointProbeResult r[kJoints];
  std::string error;
  ASSERT_TRUE(probeJoints(s, probe, fake::fakeSystemCalls(), r, nullptr, nullptr, &error)) << error;
  for (int i = 0; i < kJoints; ++i) {
    EXPECT_TRUE(r[i].moved);
    EXPECT_FALSE(r[i].direction_ok);
    EXPECT_EQ(r[i].falling_samples, 0u);
    EXPECT_NE(r[i].verdict[0].find("does not reach the counter's UP_DOWN input"), std::string::npos) << r[i].verdict[0];
  }
  EXPECT_FALSE(r[0].scale_ok);
  EXPECT_NE(r[0].verdict.back().find("NOT plausible"), std::string::npos) << r[0].verdict.back();
}

}  // namespace
}  // namespace armd::comedi
