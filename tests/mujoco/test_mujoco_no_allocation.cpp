// The control cycle on the MuJoCo backend allocates nothing either (malloc interposed in
// armd_alloc_tests): mj_step / mj_forward work in mjData's preallocated stack, and the
// shared sensor path, the JR3 from the MJCF sensors, the pushes through xfrc_applied and
// the wall's contact detection are all on the cycle here.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "armd/runtime/control_cycle.hpp"
#include "mujoco/mujoco_config.hpp"

namespace armd {
namespace {

TEST(ControlCycle, StepOnTheMujocoBackendAllocatesNothing) {
  LoadedConfig loaded;
  const std::string src = ARMD_SOURCE_DIR;
  loadConfig(src + "/config/mujoco_estimate_stationary.yaml",
             {"mujoco.model=" + src + "/config/mujoco/pitch_roll.xml", "trajectory.phases.1.duration_s=20",
              "trajectory.phases.3.duration_s=8", "run.control_log_rate_hz=3000",
              "sim.external_force.pushes.0.start_s=31", "sim.wall.enabled=true", "sim.wall.point_m=[0, 0, -0.3]",
              "sim.wall.normal=[0, 0, 1]", "sim.wall.active_from_s=5", "compliance.enabled=true",
              "compliance.source=sensor"},
             &loaded);
  const mujoco::MujocoPlant plant = mujoco::readMujocoSettings(mujocoSection(loaded), simSection(loaded), loaded.config);
  mujoco::MujocoBackend hal(plant.settings);
  SpscQueue<ControlRecord> control_queue(1 << 12);
  SpscQueue<ParamsRecord> params_queue(16);
  SpscQueue<EstimateRecord> estimate_queue(1 << 12);
  SpscQueue<ComplianceRecord> compliance_queue(1 << 12);
  ControlCycle cycle(loaded.config, hal, control_queue, params_queue);
  cycle.setEstimateLog(&estimate_queue);
  cycle.setComplianceLog(&compliance_queue);
  std::string error;
  ASSERT_TRUE(cycle.configure(&error)) << error;
  cycle.start();
  std::uint64_t steps = 0, estimates = 0;
  double max_force = 0.0;
  const std::uint64_t before = test::allocationCount();
  CycleStatus status = CycleStatus::kRunning;
  while (status == CycleStatus::kRunning) {
    {
      test::CountingScope scope;
      status = cycle.step();
    }
    ++steps;
    max_force = std::max(max_force, cycle.forceEstimate().norm());
    ControlRecord r;
    while (control_queue.tryPop(r)) {
    }
    ParamsRecord p;
    while (params_queue.tryPop(p)) {
    }
    EstimateRecord e;
    while (estimate_queue.tryPop(e)) ++estimates;
    ComplianceRecord c;
    while (compliance_queue.tryPop(c)) {
    }
  }
  EXPECT_EQ(status, CycleStatus::kFinished);
  EXPECT_GT(steps, 90000u);
  EXPECT_EQ(test::allocationCount() - before, 0u) << "heap allocations inside ControlCycle::step() on MuJoCo";
  EXPECT_GT(estimates, 5000u);  // the scoring stream ran through the test phase
  EXPECT_GT(max_force, 5.0);  // the estimators saw the push
}

}  // namespace
}  // namespace armd
