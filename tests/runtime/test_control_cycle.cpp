// The control cycle against the simulated arm with injected faults: every fault ends in a
// defined stop with the outputs at zero volts.
#include <gtest/gtest.h>
#include <cmath>
#include <functional>
#include <sstream>

#include "armd/runtime/control_cycle.hpp"
#include "../support/sim_cycle_rig.hpp"
#include "../support/test_util.hpp"

namespace armd {
namespace {

// A ControlCycle on the simulated arm, driven in virtual time with the logger's part done
// inline.
struct SimRig : test::SimCycleRig {
  using SimCycleRig::SimCycleRig;

  // Runs until simulated time t or a stop; returns the largest step of the logged desired
  // position [rad].
  double runUntil(double t, CycleStatus* status) {
    double worst = 0.0;
    Vec2 prev(NAN, NAN);
    *status = CycleStatus::kRunning;
    while (hal->timeS() < t) {
      *status = cycle->step();
      ControlRecord r;
      while (control_queue.tryPop(r)) {
        const Vec2 q_d(r.q_d[0], r.q_d[1]);
        if (prev.allFinite()) worst = std::max(worst, (q_d - prev).cwiseAbs().maxCoeff());
        prev = q_d;
      }
      ParamsRecord p;
      while (params_queue.tryPop(p)) {
      }
      if (*status != CycleStatus::kRunning) break;
    }
    return worst;
  }

  CycleStatus run() {
    CycleStatus s = CycleStatus::kRunning;
    runUntil(1e300, &s);
    return s;
  }
};

// The default training, shortened, with one injected fault.
struct Rig : SimRig {
  explicit Rig(const std::string& fault)
      : SimRig("config/sim_train.yaml", {"trajectory.phases.1.duration_s=20", "sim.faults=[" + fault + "]"}) {}
};

TEST(ControlCycleFaults, NanCurrentIsASafetyStopWithZeroOutputs) {
  Rig rig("{type: nan_current, time_s: 5, joint: 2}");
  EXPECT_EQ(rig.run(), CycleStatus::kSafetyStop);
  EXPECT_TRUE(rig.cycle->stats().faults & kFaultNonFinite);
  EXPECT_EQ(rig.cycle->stats().fault_joint, 1);
  EXPECT_NEAR(rig.hal->timeS(), 5.0, 2.0 / 3000);
  EXPECT_EQ(rig.hal->lastCommandVolts(), Vec2::Zero());
}

TEST(ControlCycleFaults, WriteAndReadErrorsAreHardwareFaults) {
  for (const char* fault : {"{type: write_error, time_s: 3}", "{type: read_error, time_s: 3}"}) {
    Rig rig(fault);
    EXPECT_EQ(rig.run(), CycleStatus::kHardwareFault) << fault;
    EXPECT_EQ(rig.hal->lastCommandVolts(), Vec2::Zero()) << fault;
    EXPECT_NEAR(rig.hal->timeS(), 3.0, 2.0 / 3000) << fault;
  }
}

TEST(ControlCycleFaults, EncoderSpikeIsRejectedByReReading) {
  Rig rig("{type: encoder_spike, time_s: 4, joint: 1, spike_counts: 50000}");
  EXPECT_EQ(rig.run(), CycleStatus::kFinished);
  EXPECT_EQ(rig.cycle->stats().encoder_rereads, 1u);
  EXPECT_EQ(rig.cycle->stats().encoder_glitches_kept, 0u);
  EXPECT_LT(rig.cycle->stats().tracking_max[0], 1e-3);  // the spike never reached the controller
}

TEST(ControlCycleFaults, JumpThatSurvivesEveryReReadIsAFaultUnlessTakenAsMotion) {
  {
    Rig rig("{type: encoder_jump, time_s: 4, joint: 2, spike_counts: 50000}");
    EXPECT_EQ(rig.run(), CycleStatus::kSafetyStop);
    EXPECT_TRUE(rig.cycle->stats().faults & kFaultEncoderJump);
    EXPECT_EQ(rig.cycle->stats().fault_joint, 1);
    EXPECT_NEAR(rig.hal->timeS(), 4.0, 1.5 / 3000);       // on the cycle that saw it
    EXPECT_EQ(rig.cycle->stats().encoder_rereads, 4u);    // after every re-read
    EXPECT_EQ(rig.hal->lastCommandVolts(), Vec2::Zero());
  }
  {
    SimRig rig("config/sim_train.yaml", {"trajectory.phases.1.duration_s=20", "state_estimation.glitch_response=motion",
                                         "sim.faults=[{type: encoder_jump, time_s: 4, joint: 2, spike_counts: 50}]"});
    CycleStatus status = CycleStatus::kRunning;
    rig.runUntil(6.0, &status);
    EXPECT_EQ(status, CycleStatus::kRunning);  // 50 counts = 54 urad, taken as motion and tracked out
    // The jump's sample and the two after it, while the smoothed velocity recovers.
    EXPECT_EQ(rig.cycle->stats().encoder_glitches_kept, 3u);
  }
}

TEST(ControlCycleFaults, StuckEncoderStopsOnSaturationBeforeTheArmRunsAway) {
  // The frozen reading looks like a jump too; taken as motion here, the saturation check
  // is what stops it (with the default glitch_response the jump fault stops it first).
  SimRig rig("config/sim_train.yaml", {"trajectory.phases.1.duration_s=20", "state_estimation.glitch_response=motion",
                                       "sim.faults=[{type: encoder_stuck, time_s: 5, joint: 1}]"});
  Vec2 q_before;
  // Run to the fault, note the true pose, then to the stop.
  while (rig.hal->timeS() < 5.0) ASSERT_EQ(rig.cycle->step(), CycleStatus::kRunning);
  q_before = rig.hal->plant().q();
  EXPECT_EQ(rig.run(), CycleStatus::kSafetyStop);
  EXPECT_TRUE(rig.cycle->stats().faults & kFaultSaturation);
  EXPECT_LT(rig.hal->timeS() - 5.0, 0.06);
  EXPECT_LT((rig.hal->plant().q() - q_before).norm(), 0.1);
  EXPECT_EQ(rig.hal->lastCommandVolts(), Vec2::Zero());
}

}  // namespace
}  // namespace armd

namespace armd {
namespace {

using CommandRig = SimRig;

// controller.dither: the command of a test hold carries amplitude sin(2 pi f t) on top of
// what the controller computes; training and moves are untouched (the run is deterministic,
// so without it the commands are equal to the bit until the hold).
std::vector<ControlRecord> stationaryRecords(const std::vector<std::string>& extra, Vec2* hinge_step_nm = nullptr) {
  std::vector<std::string> sets{"run.control_log_rate_hz=3000", "trajectory.phases.1.duration_s=5",
                                "trajectory.phases.3.duration_s=2"};
  sets.insert(sets.end(), extra.begin(), extra.end());
  SimRig rig("config/sim_estimate_stationary.yaml", sets);
  std::vector<ControlRecord> out;
  CycleStatus status = CycleStatus::kRunning;
  while (status == CycleStatus::kRunning) {
    status = rig.cycle->step();
    ControlRecord r;
    while (rig.control_queue.tryPop(r)) out.push_back(r);
    ParamsRecord p;
    while (rig.params_queue.tryPop(p)) {
    }
  }
  EXPECT_EQ(status, CycleStatus::kFinished);
  if (hinge_step_nm) {
    for (int i = 0; i < 2; ++i) {
      const HingeFriction& h = rig.cycle->controller().hinge(i);
      (*hinge_step_nm)[i] = std::max(std::abs(h.positive()), std::abs(h.negative()));
    }
  }
  return out;
}

// hinge_fraction: the amplitude is that fraction of the learned Coulomb step.
TEST(Dither, HingeFractionScalesWithTheLearnedCoulombStep) {
  Vec2 step = Vec2::Zero();
  const std::vector<std::string> hinge{"controller.hinge.enabled=true", "controller.hinge.coulomb_step=true"};
  std::vector<std::string> sets = hinge;
  sets.push_back("controller.dither.hinge_fraction=1.0");
  const std::vector<ControlRecord> plain = stationaryRecords(hinge);
  const std::vector<ControlRecord> dithered = stationaryRecords(sets, &step);
  ASSERT_EQ(plain.size(), dithered.size());
  ASSERT_GT(step.minCoeff(), 0.05);  // 5 s of training learns some step on this smooth arm
  double c[2] = {0, 0}, s[2] = {0, 0};
  std::size_t n = 0;
  for (std::size_t k = 0; k < plain.size(); ++k) {
    if (dithered[k].phase < 3) continue;
    ++n;
    const double ph = 2.0 * M_PI * 200.0 * dithered[k].t_s;
    for (int i = 0; i < 2; ++i) {
      const double d = dithered[k].tau_cmd_nm[i] - plain[k].tau_cmd_nm[i];
      c[i] += d * std::cos(ph);
      s[i] += d * std::sin(ph);
    }
  }
  ASSERT_GT(n, 5000u);
  for (int i = 0; i < 2; ++i) {
    const double line = 2.0 * std::hypot(c[i], s[i]) / n;
    EXPECT_GT(line, step[i]) << i;  // the dither plus the position loop's answer
    EXPECT_LT(line, 2.0 * step[i]) << i;  // measured 1.1 / 1.7 x
  }
}

TEST(Dither, ActsOnlyInTestHoldsWithItsAmplitudeAndFrequency) {
  const std::vector<ControlRecord> plain = stationaryRecords({});
  const std::vector<ControlRecord> dithered =
      stationaryRecords({"controller.dither.amplitude_nm=[6, 5]", "controller.dither.frequency_hz=200"});
  ASSERT_EQ(plain.size(), dithered.size());
  std::size_t before_hold = 0, in_hold = 0;
  double c[2][2] = {{0, 0}, {0, 0}}, s[2][2] = {{0, 0}, {0, 0}};  // [run][joint]
  for (std::size_t k = 0; k < plain.size(); ++k) {
    if (dithered[k].phase < 3) {
      ++before_hold;
      EXPECT_EQ(plain[k].tau_cmd_nm[0], dithered[k].tau_cmd_nm[0]) << plain[k].t_s;
      EXPECT_EQ(plain[k].tau_cmd_nm[1], dithered[k].tau_cmd_nm[1]) << plain[k].t_s;
      continue;
    }
    ++in_hold;
    const double ph = 2.0 * M_PI * 200.0 * dithered[k].t_s;
    for (int i = 0; i < 2; ++i) {
      c[0][i] += plain[k].tau_cmd_nm[i] * std::cos(ph);
      s[0][i] += plain[k].tau_cmd_nm[i] * std::sin(ph);
      c[1][i] += dithered[k].tau_cmd_nm[i] * std::cos(ph);
      s[1][i] += dithered[k].tau_cmd_nm[i] * std::sin(ph);
    }
  }
  ASSERT_GT(before_hold, 30000u);
  ASSERT_GT(in_hold, 5000u);
  auto line = [&](int run, int i) { return 2.0 * std::hypot(c[run][i], s[run][i]) / in_hold; };
  EXPECT_LT(line(0, 0), 0.1);
  EXPECT_LT(line(0, 1), 0.1);
  // The 200 Hz line of the held command: the dither plus the position loop's answer to
  // the motion it causes (on this smooth-friction arm 7.7 / 6.8 N m for 6 / 5 N m).
  EXPECT_GT(line(1, 0), 6.0);
  EXPECT_LT(line(1, 0), 9.0);
  EXPECT_GT(line(1, 1), 5.0);
  EXPECT_LT(line(1, 1), 8.0);
}

// Issue 17: the dither serves the estimators in a planned test hold only; an operator hold
// (armd ctl hold) never dithers, whatever phase the plan is in.
TEST(Dither, NeverInAnOperatorHold) {
  SimRig rig("config/sim_estimate_stationary.yaml",
             {"trajectory.phases.1.duration_s=4", "trajectory.phases.3.duration_s=3",
              "controller.dither.amplitude_nm=[6, 5]", "sim.external_force.pushes=[]"});
  CycleStatus status = CycleStatus::kRunning;
  rig.runUntil(12.5, &status);  // 0.8 s into the planned hold
  ASSERT_EQ(status, CycleStatus::kRunning);
  const std::uint64_t planned = rig.cycle->stats().dither_cycles;
  EXPECT_GT(planned, 2000u);
  ASSERT_TRUE(rig.cycle->applyCommand(OperatorCommand::kHold));
  rig.runUntil(14.0, &status);
  EXPECT_EQ(status, CycleStatus::kRunning);
  EXPECT_EQ(rig.cycle->stats().dither_cycles, planned);  // not one cycle more
  EXPECT_LT(rig.hal->plant().dq().norm(), 0.01);         // held
}

// The saturation stop (issue 17): 3 kHz, a 0.05 s run (150 cycles) or half of a 0.2 s
// window (300 of 600) at one limit. Returns the cycle of the stop (-1: none in `cycles`).
long firstStop(SaturationMonitor& m, long cycles, const std::function<double(long)>& command_nm,
               double limit_nm, SaturationVerdict* why = nullptr) {
  for (long n = 0; n < cycles; ++n) {
    const double c = command_nm(n);
    const SaturationVerdict v = m.update(std::abs(c) >= limit_nm, c >= 0.0);
    if (v != SaturationVerdict::kOk) {
      if (why) *why = v;
      return n;
    }
  }
  return -1;
}

TEST(SaturationWindow, AClippedSineTripsTheWindowWhereTheRunNeverLasts) {
  SaturationMonitor m;
  const auto configure = [&](double fraction) { m.configure(150, 600, static_cast<std::uint64_t>(fraction * 600)); };
  // A 200 Hz sine about 33 N m with 30 N m of amplitude against a 31 N m cap: clipped in 56 %
  // of each 15-cycle period, never more than 9 cycles in a row.
  const auto clipped_sine = [](long n) { return 33.0 + 30.0 * std::sin(2.0 * M_PI * 200.0 * n / 3000.0); };
  SaturationVerdict why = SaturationVerdict::kOk;
  configure(1.0);  // the run rule alone, as before issue 17: never
  EXPECT_EQ(firstStop(m, 30000, clipped_sine, 31.0), -1);
  configure(0.5);  // the window: within its first 0.2 s
  const long stop = firstStop(m, 30000, clipped_sine, 31.0, &why);
  EXPECT_EQ(why, SaturationVerdict::kStopWindow);
  EXPECT_GT(stop, 500);
  EXPECT_LT(stop, 600);
  // The same on the negative side.
  configure(0.5);
  EXPECT_GT(firstStop(m, 30000, [&](long n) { return -clipped_sine(n); }, 31.0), 0);
  // Stuck at the limit: the run rule, after 0.05 s.
  configure(0.5);
  EXPECT_EQ(firstStop(m, 30000, [](long) { return 40.0; }, 31.0, &why), 150);
  EXPECT_EQ(why, SaturationVerdict::kStopRun);
  // Clipped on both peaks (a symmetric 40 N m sine: 28 % each way, like the rig-like dynamic
  // test's chatter, 29 % at most on one side): counted, no stop.
  configure(0.5);
  EXPECT_EQ(firstStop(m, 30000, [](long n) { return 40.0 * std::sin(2.0 * M_PI * 200.0 * n / 3000.0); }, 31.0), -1);
  EXPECT_GT(m.inWindow(true), 100u);
  EXPECT_GT(m.inWindow(false), 100u);
  // The window forgets: 250 clipped cycles, a pause of one window, 250 more.
  configure(0.5);
  EXPECT_EQ(firstStop(m, 2000, [](long n) { return n % 1000 < 250 && n % 10 < 9 ? 40.0 : 0.0; }, 31.0), -1);
}

// Only the dither gives way to the cap (90 % of the drive limit): the control torque is
// never cut, and where it alone reaches the cap there is no dither (issue 17).
TEST(Dither, OnlyTheDitherGivesWayToTheCap) {
  const Vec2 cap(31.0, 30.8);
  bool capped = true;
  EXPECT_EQ(addDitherWithinCap(Vec2(10, -5), Vec2(7, 4), cap, &capped), Vec2(17, -1));
  EXPECT_FALSE(capped);
  EXPECT_EQ(addDitherWithinCap(Vec2(28, -29), Vec2(7, -4), cap, &capped), Vec2(31, -30.8));  // the dither clipped
  EXPECT_TRUE(capped);
  EXPECT_EQ(addDitherWithinCap(Vec2(28, 0), Vec2(-7, 4), cap, &capped), Vec2(21, 4));  // the other way: whole
  EXPECT_FALSE(capped);
  EXPECT_EQ(addDitherWithinCap(Vec2(33, -32), Vec2(-7, 5), cap, &capped), Vec2(33, -32));  // no room: no dither
  EXPECT_TRUE(capped);
}

// In the cycle: the capped cycles of a 30 N m dither in the idealised stationary hold are
// counted, and the control torque alone decides the saturation stop.
TEST(Dither, CappedCyclesAreCountedInTheCycle) {
  SimRig rig("config/sim_estimate_stationary.yaml",
             {"trajectory.phases.1.duration_s=4", "trajectory.phases.3.duration_s=1",
              "controller.dither.amplitude_nm=[30, 0]", "sim.external_force.pushes=[]"});
  EXPECT_EQ(rig.run(), CycleStatus::kFinished);
  const CycleStats& st = rig.cycle->stats();
  EXPECT_EQ(st.dither_cycles, 3000u);  // the 1 s hold
  EXPECT_GT(st.dither_capped_cycles, 300u);
  EXPECT_LT(st.dither_capped_cycles, st.dither_cycles);
}

TEST(OperatorCommands, HoldAtFullSpeedBrakesWithoutJumpOrSaturation) {
  // Joint 1 near 0.9 rad/s at t = 3.5 s of the training: hold must brake, not stop dead.
  CommandRig rig("config/sim_train.yaml", {"run.control_log_rate_hz=3000"});
  CycleStatus status = CycleStatus::kRunning;
  rig.runUntil(3.5, &status);
  ASSERT_EQ(status, CycleStatus::kRunning);
  EXPECT_TRUE(rig.cycle->applyCommand(OperatorCommand::kHold));
  const double worst_step = rig.runUntil(6.0, &status);
  EXPECT_EQ(status, CycleStatus::kRunning);
  EXPECT_EQ(rig.cycle->stats().clamped_cycles, 0u);
  EXPECT_LT(worst_step, 1.0 / 3000 * 1.01);  // never faster than the 0.95 rad/s it had
  EXPECT_LT(rig.hal->plant().dq().norm(), 1e-3);  // at rest, holding
}

TEST(OperatorCommands, HoldDuringACompliantPushKeepsTheDeflection) {
  CommandRig rig("config/sim_compliance_sensor.yaml",
                 {"run.control_log_rate_hz=3000", "trajectory.phases.1.duration_s=60",
                  "sim.external_force.pushes.0.start_s=75"});
  CycleStatus status = CycleStatus::kRunning;
  rig.runUntil(85.0, &status);  // under the push, deflected
  ASSERT_EQ(status, CycleStatus::kRunning);
  EXPECT_TRUE(rig.cycle->applyCommand(OperatorCommand::kHold));
  const double worst_step = rig.runUntil(90.0, &status);
  EXPECT_EQ(status, CycleStatus::kRunning);
  EXPECT_LT(worst_step, 1e-4);  // no jump of the desired pose
}

TEST(OperatorCommands, RetrainThatWouldCrossASoftLimitIsRefusedAndCommandsWaitForTheFirstCycle) {
  CommandRig rig("config/sim_train.yaml", {});
  EXPECT_FALSE(rig.cycle->applyCommand(OperatorCommand::kHold));  // not running yet
  CycleStatus status = CycleStatus::kRunning;
  rig.runUntil(5.5, &status);  // joint 1 at about +0.47 rad: (4-4) from there reaches 1.47 rad
  EXPECT_FALSE(rig.cycle->applyCommand(OperatorCommand::kRetrain));
  EXPECT_FALSE(rig.cycle->retrainFits(Vec2(0.5, -M_PI)));
  EXPECT_TRUE(rig.cycle->retrainFits(Vec2(-1.1, -M_PI)));
  rig.runUntil(8.0, &status);
  EXPECT_EQ(status, CycleStatus::kRunning);
}

}  // namespace
}  // namespace armd

namespace armd {
namespace {

// Issue 18: the policy at the rig's own limits (config/train.yaml: 50 us, 10 in a row,
// 1000 us), on the control cycle with the simulated arm's sample clock as the mocked clock
// (whole periods of 333 us): a stall of 2 periods (0.67 ms late) is one miss, one of 4
// periods (1.33 ms late) stops on the stalled sample.
TEST(DeadlineSupervision, AtTheRigsOwnLimits) {
  for (const double stall_s : {2.0 / 3000, 4.0 / 3000}) {
    SimRig rig("config/sim_train.yaml",
               {"trajectory.phases.1.duration_s=20", "realtime.deadline_tolerance_us=50",
                "realtime.max_consecutive_misses=10", "realtime.hard_limit_us=1000",
                "sim.faults=[{type: stall, time_s: 2, duration_s: " + std::to_string(stall_s) + "}]"});
    CycleStatus status = CycleStatus::kRunning;
    rig.runUntil(3.0, &status);
    if (stall_s < 0.001) {
      EXPECT_EQ(status, CycleStatus::kRunning);
    } else {
      EXPECT_EQ(status, CycleStatus::kSafetyStop);
      EXPECT_TRUE(rig.cycle->stats().faults & kFaultDeadline);
      EXPECT_NEAR(rig.hal->timeS(), 2.0, 0.002);
      EXPECT_EQ(rig.hal->lastCommandVolts(), Vec2::Zero());
    }
  }
  DeadlinePolicy policy;  // ten 60 us wake-ups in a row, the rig's count
  policy.configure({50e-6, 1e-3, 10});
  for (int i = 0; i < 9; ++i) EXPECT_EQ(policy.check(60e-6), DeadlineVerdict::kMiss);
  EXPECT_EQ(policy.check(60e-6), DeadlineVerdict::kStopConsecutive);
}

TEST(DeadlinePolicy, MissesCountInARowAndTheHardLimitStopsAtOnce) {
  DeadlinePolicy policy;
  policy.configure({50e-6, 1e-3, 3});
  EXPECT_EQ(policy.check(49e-6), DeadlineVerdict::kOnTime);
  EXPECT_EQ(policy.check(51e-6), DeadlineVerdict::kMiss);
  EXPECT_EQ(policy.check(60e-6), DeadlineVerdict::kMiss);
  EXPECT_EQ(policy.check(10e-6), DeadlineVerdict::kOnTime);  // an on-time cycle ends the run of misses
  EXPECT_EQ(policy.consecutive(), 0u);
  EXPECT_EQ(policy.check(51e-6), DeadlineVerdict::kMiss);
  EXPECT_EQ(policy.check(51e-6), DeadlineVerdict::kMiss);
  EXPECT_EQ(policy.check(51e-6), DeadlineVerdict::kStopConsecutive);  // the third in a row
  EXPECT_EQ(policy.misses(), 5u);
  EXPECT_EQ(policy.maxConsecutive(), 3u);

  policy.reset();
  EXPECT_EQ(policy.check(0.9e-3), DeadlineVerdict::kMiss);
  policy.reset();
  EXPECT_EQ(policy.check(1.001e-3), DeadlineVerdict::kStopHardLimit);  // one cycle is enough
  EXPECT_NEAR(policy.worstLatenessS(), 1.001e-3, 1e-12);

  // Releases jumped over after an overrun are misses: 2 skipped + the late cycle = 3 in a row.
  policy.reset();
  EXPECT_EQ(policy.check(0.4e-3, 2), DeadlineVerdict::kStopConsecutive);
  EXPECT_EQ(policy.misses(), 3u);
}

// A stall in the HAL read on the virtual clock: the simulated time moves on by the stall,
// and the cycle that sees the long sample interval stops before anything uses it.
TEST(DeadlineSupervision, StallInTheReadIsADeadlineStopOnTheStalledCycleInVirtualTime) {
  Rig rig("{type: stall, time_s: 3, duration_s: 0.03}");
  const double period = 1.0 / 3000;
  EXPECT_EQ(rig.run(), CycleStatus::kSafetyStop);
  EXPECT_TRUE(rig.cycle->stats().faults & kFaultDeadline);
  EXPECT_NEAR(rig.hal->timeS(), 3.03, 1.5 * period);          // stopped in the stalled cycle
  EXPECT_EQ(rig.hal->lastCommandVolts(), Vec2::Zero());
  const FlightRecorder& ring = rig.cycle->flightRecorder();
  const FlightRecord& last = ring.at(ring.size() - 1);
  EXPECT_EQ(last.output_written, 0);                           // nothing computed from the 30 ms step
  EXPECT_NEAR(last.dt_s[0], 0.03 + period, 1e-9);
  EXPECT_TRUE(last.fault_flags & kFaultDeadline);
  const FlightRecord& before = ring.at(ring.size() - 2);
  EXPECT_EQ(before.output_written, 1);
  EXPECT_NEAR(before.dt_s[0], period, 1e-9);
  EXPECT_EQ(before.fault_flags, 0u);
}

TEST(DeadlineSupervision, ComputeOverrunStopsAtTheNextSampleAndAShortStallIsOnlyAMiss) {
  {
    Rig rig("{type: overrun, time_s: 3, duration_s: 0.03}");
    EXPECT_EQ(rig.run(), CycleStatus::kSafetyStop);
    EXPECT_TRUE(rig.cycle->stats().faults & kFaultDeadline);
    EXPECT_NEAR(rig.hal->timeS(), 3.03, 2.5 / 3000);
    EXPECT_EQ(rig.hal->lastCommandVolts(), Vec2::Zero());
  }
  {
    // 0.5 ms, which the virtual clock rounds to two periods (0.67 ms): beyond the 50 us
    // tolerance, within the 1 ms hard limit of the defaults. The late cycle and the two
    // sample instants it jumped over are three misses, and the run goes on.
    Rig rig("{type: stall, time_s: 3, duration_s: 0.0005}");
    CycleStatus status = CycleStatus::kRunning;
    rig.runUntil(4.0, &status);
    EXPECT_EQ(status, CycleStatus::kRunning);
    EXPECT_EQ(rig.cycle->sampleDeadlines().misses(), 3u);
    EXPECT_EQ(rig.cycle->sampleDeadlines().maxConsecutive(), 3u);
    EXPECT_NEAR(rig.cycle->sampleDeadlines().worstLatenessS(), 2.0 / 3000, 1e-9);
  }
}

TEST(FlightRecorder, KeepsTheLastTwoSecondsInOrderAndWritesThemAsCsv) {
  Rig rig("{type: nan_current, time_s: 5, joint: 2}");
  EXPECT_EQ(rig.run(), CycleStatus::kSafetyStop);
  const FlightRecorder& ring = rig.cycle->flightRecorder();
  ASSERT_EQ(ring.capacity(), 6000u);  // kFlightRecorderS = 2 s at 3 kHz
  ASSERT_EQ(ring.size(), ring.capacity());
  EXPECT_EQ(ring.total(), 15001u);    // every step() since start, the faulting one included
  for (std::size_t i = 1; i < ring.size(); ++i) {
    ASSERT_EQ(ring.at(i).cycle, ring.at(i - 1).cycle + 1);
    ASSERT_NEAR(ring.at(i).t_s - ring.at(i - 1).t_s, 1.0 / 3000, 1e-9);
  }
  EXPECT_NEAR(ring.at(0).t_s, 5.0 - 5999.0 / 3000, 1e-6);
  const FlightRecord& last = ring.at(ring.size() - 1);
  EXPECT_TRUE(std::isnan(last.monitor_v[1]));
  EXPECT_TRUE(last.fault_flags & kFaultNonFinite);
  EXPECT_EQ(last.output_written, 0);
  EXPECT_EQ(ring.at(ring.size() - 2).output_written, 1);
  EXPECT_EQ(ring.at(ring.size() - 2).adapting, 1);

  test::TempDir dir;
  ASSERT_EQ(writeFlightRecorderCsv(dir / "fault_ring.csv", ring), "");
  const std::string csv = test::readFile(dir / "fault_ring.csv");
  std::istringstream lines(csv);
  std::string header, row, last_row;
  std::getline(lines, header);
  EXPECT_EQ(header.rfind("cycle,t_s,", 0), 0u);
  int rows = 0, header_columns = 1;
  for (char c : header) header_columns += c == ',';
  while (std::getline(lines, row)) {
    ++rows;
    int columns = 1;
    for (char c : row) columns += c == ',';
    ASSERT_EQ(columns, header_columns) << row;
    last_row = row;
  }
  EXPECT_EQ(rows, 6000);
  EXPECT_EQ(last_row.rfind("15000,", 0), 0u) << last_row;
  EXPECT_NE(last_row.find(",nan,"), std::string::npos);
  EXPECT_EQ(last_row.substr(last_row.rfind(',') + 1), std::to_string(kFaultNonFinite));
}

}  // namespace
}  // namespace armd
