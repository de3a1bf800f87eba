// Issue 30: the plant follows the cycle's time line. Latency tables (cyclictest, armd's
// summary.json, a lognormal law) against the numbers they were built from; the timed sim
// backend against a plant integrated on its own to the same instants; the real clock's
// samples carry the real interval; and closed loop through the binary: a replay repeats bit
// for bit, the bad machine ends in a deadline stop, the PREEMPT_RT one completes.
#include <gtest/gtest.h>
#include <time.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "../support/test_util.hpp"
#include "armd/core/arm_model.hpp"
#include "armd/runtime/timing_histogram.hpp"
#include "armd/runtime/yaml_reader.hpp"
#include "sim/sim_backend.hpp"
#include "sim/wakeup_latency.hpp"

namespace armd::sim {
namespace {

std::vector<double> drawUs(const LatencyTable& t, int n, std::uint64_t seed = 7) {
  WakeupLatency w;
  w.configure(t, seed);
  std::vector<double> out(static_cast<std::size_t>(n));
  for (double& v : out) v = w.drawS() * 1e6;
  return out;
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size() - 1))];
}

// As `cyclictest -m -S -p 80 -i 333 -h 10 -q` prints it, two threads.
const char* kCyclictest =
    "# /dev/cpu_dma_latency set to 0us\n"
    "# Histogram\n"
    "000000 000000\t000000\n"
    "000001 000100\t000300\n"
    "000002 000500\t000100\n"
    "000003 000000\t000000\n"
    "000004 000000\t000000\n"
    "000005 000000\t000000\n"
    "000006 000000\t000000\n"
    "000007 000000\t000000\n"
    "000008 000000\t000000\n"
    "000009 000000\t000000\n"
    "# Total: 000001000 000000400\n"
    "# Min Latencies: 00001 00001\n"
    "# Avg Latencies: 00002 00001\n"
    "# Max Latencies: 00040 00002\n"
    "# Histogram Overflows: 00000 00000\n";

TEST(WakeupLatency, CyclictestHistogramSumsItsThreadsAndSpreadsTheOverflowsUpToTheMax) {
  std::string text = kCyclictest;
  text.replace(text.find("# Histogram Overflows: 00000 00000"), 34, "# Histogram Overflows: 00200 00000");
  const LatencyTable t = parseCyclictestHistogram(text, "m.hist");
  // [1,2) 400, [2,3) 600, overflow [10, 40) 200: 1200 samples.
  ASSERT_EQ(t.cdf.size(), 3u);
  EXPECT_DOUBLE_EQ(t.cdf[0], 400.0 / 1200);
  EXPECT_DOUBLE_EQ(t.lower_us[2], 10.0);
  EXPECT_DOUBLE_EQ(t.upper_us[2], 40.0);
  const std::vector<double> d = drawUs(t, 200000);
  const double above = static_cast<double>(std::count_if(d.begin(), d.end(), [](double v) { return v >= 10.0; }));
  EXPECT_NEAR(above / static_cast<double>(d.size()), 200.0 / 1200, 0.004);
  EXPECT_GE(*std::min_element(d.begin(), d.end()), 1.0);
  EXPECT_LE(*std::max_element(d.begin(), d.end()), 40.0);
  double mean = 0.0;
  for (double v : d) mean += v / static_cast<double>(d.size());
  EXPECT_NEAR(mean, (400 * 1.5 + 600 * 2.5 + 200 * 25.0) / 1200, 0.1);  // 5.92 us
}

TEST(WakeupLatency, CyclictestErrorsNameTheFileAndLine) {
  try {
    parseCyclictestHistogram("# Histogram\n000001 12\n000002 x\n", "rig.hist");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("rig.hist:3"), std::string::npos) << e.what();
  }
  std::string overflow = kCyclictest;
  overflow.replace(overflow.find("# Histogram Overflows: 00000 00000"), 34, "# Histogram Overflows: 00003 00000");
  overflow.replace(overflow.find("# Max Latencies: 00040 00002"), 28, "# Max Latencies: 00004 00002");
  EXPECT_THROW(parseCyclictestHistogram(overflow, "rig.hist"), ConfigError);  // overflows below the last bin
  EXPECT_THROW(parseCyclictestHistogram("# nothing\n", "rig.hist"), ConfigError);
}

TEST(WakeupLatency, ArmdsOwnSummaryHistogramReplaysItsPercentiles) {
  // A run's histogram as summary.json holds it (timing.wakeup_latency_us).
  TimingHistogram h(0.5, 50000.0);
  const std::vector<double> source = drawUs(lognormalLaw(30.0, 200.0, 9000.0), 100000, 3);
  for (double v : source) h.add(v);
  const TimingHistogram::LogBins bins = h.logBins();
  nlohmann::json upper = nlohmann::json::array();
  for (double u : bins.upper_us) upper.push_back(std::isfinite(u) ? nlohmann::json(u) : nlohmann::json(nullptr));
  nlohmann::json s;
  s["timing"]["wakeup_latency_us"] = {
      {"max", h.max()}, {"histogram", {{"lower_us", bins.lower_us}, {"upper_us", upper}, {"count", bins.count}}}};
  const LatencyTable t = parseSummaryHistogram(s.dump(), "summary.json");
  const std::vector<double> replay = drawUs(t, 100000, 11);
  // Within one summary bin (19 % wide) of the run's own.
  for (double p : {50.0, 99.0, 99.9}) {
    EXPECT_NEAR(percentile(replay, p) / percentile(source, p), 1.0, 0.19) << "p" << p;
  }
  EXPECT_LE(*std::max_element(replay.begin(), replay.end()), h.max());
  try {
    parseSummaryHistogram("{\"timing\": {}}", "run/summary.json");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("run/summary.json: no timing.wakeup_latency_us"), std::string::npos)
        << e.what();
  }
}

TEST(WakeupLatency, LognormalLawHitsItsMedianAndP99AndNeverPassesItsMax) {
  const std::vector<double> d = drawUs(lognormalLaw(5.0, 20.0, 100.0), 400000);
  EXPECT_NEAR(percentile(d, 50), 5.0, 0.1);
  EXPECT_NEAR(percentile(d, 99), 20.0, 0.5);
  EXPECT_LE(*std::max_element(d.begin(), d.end()), 100.0);
  EXPECT_GT(*std::max_element(d.begin(), d.end()), 50.0);  // the tail past the rig's 50 us tolerance is there
}

TEST(WakeupLatency, DrawsRepeatBitForBitFromTheSeed) {
  const LatencyTable t = lognormalLaw(50.0, 300.0, 2000.0);
  const std::vector<double> a = drawUs(t, 1000, 5), b = drawUs(t, 1000, 5), c = drawUs(t, 1000, 6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

// A frictionless arm swinging under gravity with zero volts out: where it is at time t
// does not depend on how the time was cut into intervals.
SimSettings swinging() {
  SimSettings s;
  s.rate_hz = 3000.0;
  s.plant.a_true = nominalParameters();
  s.plant.friction[0].kind = FrictionModel::Kind::kNone;
  s.plant.friction[1].kind = FrictionModel::Kind::kNone;
  s.plant.initial_q_rad = Vec2(0.5, -2.0);
  return s;
}

Vec2 freeSwingAt(double t_s) {  // fine fixed steps: RK4's error far below the tolerances
  Plant p;
  p.configure(swinging().plant);
  const int n = std::max(1, static_cast<int>(std::ceil(t_s / 2e-5)));
  for (int k = 0; k < n; ++k) p.step(Vec2::Zero(), Vec3::Zero(), t_s / n);
  return p.q();
}

TEST(TimedSimBackend, EachSampleIsThePlantAtItsDelayedInstant) {
  SimSettings s = swinging();
  s.wakeup_latency = lognormalLaw(50.0, 300.0, 2000.0);  // the bad machine: intervals from 0 to 2.3 ms
  SimBackend sim(s);
  RawInputs in;
  double previous_s = -1.0, longest_s = 0.0;
  for (int k = 0; k < 600; ++k) {
    ASSERT_TRUE(sim.read(in).ok);
    EXPECT_EQ(in.sample_time_s[0], sim.timeS());  // the sample carries the plant's time
    if (previous_s >= 0.0) longest_s = std::max(longest_s, in.sample_time_s[0] - previous_s);
    previous_s = in.sample_time_s[0];
    if (k % 100 == 99) {
      const Vec2 expected = freeSwingAt(sim.timeS());
      EXPECT_NEAR(sim.plant().q()[0], expected[0], 1e-9) << "cycle " << k;
      EXPECT_NEAR(sim.plant().q()[1], expected[1], 1e-9) << "cycle " << k;
    }
    ASSERT_TRUE(sim.write(Vec2::Zero()).ok);
  }
  EXPECT_GT(longest_s, 1.0 / 3000 + 300e-6);  // some intervals were long, and integrated whole
  EXPECT_GT(previous_s, 600.0 / 3000);        // and the time line slipped behind the releases
}

// The swinging arm behind the rig-like plant's drive: one cycle of computation delay, a
// 0.3 ms current loop, stiff stiction on joint 1 (8 RK4 substeps).
SimSettings swingingOnTheRigsDrive() {
  SimSettings s = swinging();
  s.computation_delay_cycles = 1;
  s.current_loop_time_constant_s = 0.0003;
  s.plant.substeps = 8;
  s.plant.friction[0].kind = FrictionModel::Kind::kStribeck;
  s.plant.friction[0].coulomb_nm = 5.5;
  s.plant.friction[0].static_nm = 7.0;
  return s;
}

TEST(TimedSimBackend, AtZeroLatencyItIsTheUntimedPlant) {
  SimSettings s = swingingOnTheRigsDrive();
  s.monitor_noise_std_v = 0.004;
  SimSettings timed = s;
  timed.wakeup_latency = tableFromCounts({0.0}, {0.0}, {1.0}, "no latency");
  SimBackend a(s), b(timed);
  RawInputs ia, ib;
  for (int k = 0; k < 6000; ++k) {
    ASSERT_TRUE(a.read(ia).ok);
    ASSERT_TRUE(b.read(ib).ok);
    ASSERT_NEAR(ia.sample_time_s[0], ib.sample_time_s[0], 1e-12) << k;
    ASSERT_NEAR(a.plant().q()[0], b.plant().q()[0], 1e-12) << k;
    ASSERT_NEAR(a.plant().q()[1], b.plant().q()[1], 1e-12) << k;
    ASSERT_EQ(ia.monitor_volts[0], ib.monitor_volts[0]) << k;
    ASSERT_EQ(ia.counter[0], ib.counter[0]) << k;
    const Vec2 v(3.0 * std::sin(0.002 * k), -2.0 * std::cos(0.003 * k));
    ASSERT_TRUE(a.write(v).ok);
    ASSERT_TRUE(b.write(v).ok);
  }
}

// Issue 30: any jitter, 10 ns too, moved the rig-like dynamic estimation by about its whole
// margin. Half of the jittered intervals are a few ns longer than a period and were cut
// into two pieces, each with its own current-loop update: over the first half the torque
// was the current at the interval's middle instead of at its end, another current loop on
// every other cycle. Here the sample instants jitter by at most 10 ns (no offset): the arm
// stays the untimed plant's, to what it moves in those 10 ns (taken out to first order)
// and what 10 ns of current-loop settling can change: 1.2e-7 rad in 2 s (3.7e-4 rad when
// the current loop was advanced per piece).
TEST(TimedSimBackend, ANanosecondJitterLeavesTheArmAsUntimed) {
  const SimSettings s = swingingOnTheRigsDrive();
  SimSettings timed = s;
  timed.wakeup_latency = tableFromCounts({0.0}, {0.01}, {1.0}, "0 to 10 ns");
  SimBackend a(s), b(timed);
  RawInputs ia, ib;
  double worst_rad = 0.0;
  for (int k = 0; k < 6000; ++k) {
    ASSERT_TRUE(a.read(ia).ok);
    ASSERT_TRUE(b.read(ib).ok);
    const double late_s = ib.sample_time_s[0] - ia.sample_time_s[0];
    ASSERT_GE(late_s, -1e-12) << k;
    ASSERT_LE(late_s, 1.001e-8) << k;
    for (int i = 0; i < kJoints; ++i) {
      const double untimed_rad = a.plant().q()[i] + a.plant().dq()[i] * late_s;
      worst_rad = std::max(worst_rad, std::abs(b.plant().q()[i] - untimed_rad));
    }
    const Vec2 v(3.0 * std::sin(0.002 * k), -2.0 * std::cos(0.003 * k));
    ASSERT_TRUE(a.write(v).ok);
    ASSERT_TRUE(b.write(v).ok);
  }
  EXPECT_LT(worst_rad, 1e-6);
}

TEST(TimedSimBackend, AnOutputLaterThanAPeriodRephasesTheScheduleAsTheRealtimeLoopDoes) {
  SimSettings s = swinging();
  s.wakeup_latency = tableFromCounts({400.0}, {400.0}, {1.0}, "400 us always");
  SimBackend sim(s);
  RawInputs in;
  SimulatedCycleTiming timing;
  ASSERT_TRUE(sim.read(in).ok);
  EXPECT_NEAR(in.sample_time_s[0], 400e-6, 1e-15);
  ASSERT_TRUE(sim.write(Vec2::Zero()).ok);
  ASSERT_TRUE(sim.simulatedTiming(timing));
  EXPECT_NEAR(timing.wakeup_latency_s, 400e-6, 1e-15);
  EXPECT_NEAR(timing.lateness_s, 400e-6, 1e-15);
  EXPECT_EQ(timing.skipped_releases, 1u);  // the release at 333 us went by
  ASSERT_TRUE(sim.read(in).ok);            // released at 400 + 333 us, woken 400 us later
  EXPECT_NEAR(in.sample_time_s[0], 400e-6 + 1.0 / 3000 + 400e-6, 1e-12);
}

TEST(TimedSimBackend, OnTheRealClockTheSampleIntervalIsTheRealOneAndTheArmMovedThroughIt) {
  // Fails on 8617f98..fe7886a: the plant advanced one period per write whatever the clock said.
  SimSettings s = swinging();
  s.realtime_clock = true;
  SimBackend sim(s);
  RawInputs in;
  ASSERT_TRUE(sim.read(in).ok);
  ASSERT_TRUE(sim.write(Vec2::Zero()).ok);
  const double first_s = in.sample_time_s[0];
  timespec pause{0, 3000000};  // 3 ms: nine periods
  nanosleep(&pause, nullptr);
  ASSERT_TRUE(sim.read(in).ok);
  const double interval_s = in.sample_time_s[0] - first_s;
  EXPECT_GE(interval_s, 3e-3);
  EXPECT_LT(interval_s, 0.2);  // a loaded machine, but not that loaded
  EXPECT_EQ(in.sample_time_s[0], sim.timeS());
  const Vec2 expected = freeSwingAt(sim.timeS());
  EXPECT_NEAR(sim.plant().q()[0], expected[0], 1e-9);
  EXPECT_NEAR(sim.plant().q()[1], expected[1], 1e-9);
}

// Closed loop, through the binary, on the idealised plant in virtual time (20 s).
struct SimRun {
  int exit_code;
  nlohmann::json summary;
  std::string control_csv;
};

SimRun runSim(const std::string& dir, const std::string& extra) {
  const auto r =
      test::runArmdBinary("--config config/sim_realtime.yaml --set sim.clock=virtual " + extra + " --log-dir " + dir);
  SimRun out{r.exit_code, nlohmann::json(), test::readFile(dir + "/control.csv")};
  std::ifstream f(dir + "/summary.json");
  if (f) out.summary = nlohmann::json::parse(f, nullptr, false);
  if (out.summary.is_discarded() || out.summary.is_null()) ADD_FAILURE() << r.output.substr(0, 3000);
  return out;
}

TEST(TimingProfiles, APreemptRtReplayRepeatsBitForBitAndReachesThePlant) {
  test::TempDir dir;
  const std::string profile = "--config config/timing/preempt_rt.yaml";
  const SimRun a = runSim(dir / "a", profile), b = runSim(dir / "b", profile), plain = runSim(dir / "plain", "");
  ASSERT_EQ(a.exit_code, 0);
  EXPECT_EQ(a.control_csv, b.control_csv);      // bit for bit
  EXPECT_NE(a.control_csv, plain.control_csv);  // the lateness reached the plant and the law
  const nlohmann::json& w = a.summary["timing"]["wakeup_latency_us"];
  EXPECT_TRUE(w["simulated"].get<bool>());
  EXPECT_EQ(w["samples"].get<double>(), a.summary["cycles"].get<double>());
  EXPECT_NEAR(w["p99"].get<double>(), 20.0, 1.5);  // a percentile is its bin's upper edge
  EXPECT_LE(w["max"].get<double>(), 100.0);
  EXPECT_FALSE(plain.summary["timing"].contains("wakeup_latency_us"));
}

TEST(TimingProfiles, TheBadMachineIsStoppedByTheDeadlinePolicyWithTheFlightRecord) {
  test::TempDir dir;
  const std::string rig_limits = " --set realtime.hard_limit_us=1000 --set realtime.max_consecutive_misses=10";
  const SimRun bad = runSim(dir / "bad", "--config config/timing/bad_machine.yaml" + rig_limits);
  EXPECT_EQ(bad.exit_code, 4);
  EXPECT_EQ(bad.summary["exit_reason"], "deadline");
  EXPECT_TRUE(std::ifstream(dir / "bad/fault_ring.csv").good());
  EXPECT_GT(bad.summary["timing"]["deadline_misses"].get<double>(), 10.0);
  EXPECT_LT(bad.summary["sim_time_s"].get<double>(), 1.0);  // within a second, before any tracking stop
  // A stall beyond the hard limit on the good machine: stopped at it, on the stall.
  const SimRun stall = runSim(dir / "stall", "--config config/timing/preempt_rt.yaml" + rig_limits +
                                                 " --set 'sim.faults=[{type: stall, time_s: 5.0, duration_s: 0.005}]'");
  EXPECT_EQ(stall.exit_code, 4);
  EXPECT_EQ(stall.summary["exit_reason"], "deadline");
  EXPECT_NEAR(stall.summary["sim_time_s"].get<double>(), 5.0, 0.01);
  EXPECT_TRUE(std::ifstream(dir / "stall/fault_ring.csv").good());
  // ... and only then: the PREEMPT_RT machine under the same limits completes.
  const SimRun good = runSim(dir / "good", "--config config/timing/preempt_rt.yaml" + rig_limits);
  EXPECT_EQ(good.exit_code, 0);
  EXPECT_EQ(good.summary["exit_reason"], "completed");
  EXPECT_FALSE(std::ifstream(dir / "good/fault_ring.csv").good());
}

// This VM's own histogram (wake-ups up to 16.8 ms) under sim_realtime's relaxed limits:
// the arm moves through every long interval and the short one after it, and the glitch
// check takes that for what it is (before it stopped the run within a second: "encoder
// jump survived every re-read"). A real jump of 50000 counts is still stopped.
TEST(TimingProfiles, LateWakeUpsAreNotGlitchesButARealJumpStillIs) {
  test::TempDir dir;
  const std::string vm =
      "--config config/timing/this_vm.yaml --set realtime.hard_limit_us=200000"
      " --set realtime.max_consecutive_misses=1000";
  const SimRun late = runSim(dir / "late", vm);
  EXPECT_EQ(late.exit_code, 0);
  EXPECT_EQ(late.summary["exit_reason"], "completed");
  EXPECT_GT(late.summary["timing"]["wakeup_latency_us"]["max"].get<double>(), 1000.0);
  EXPECT_GT(late.summary["timing"]["deadline_misses"].get<double>(), 1000.0);
  const SimRun jump =
      runSim(dir / "jump", vm + " --set 'sim.faults=[{type: encoder_jump, time_s: 5.0, spike_counts: 50000}]'");
  EXPECT_EQ(jump.exit_code, 4);
  EXPECT_EQ(jump.summary["exit_reason"], "safety_stop");
  EXPECT_NEAR(jump.summary["sim_time_s"].get<double>(), 5.0, 0.05);
}

}  // namespace
}  // namespace armd::sim
