// The Comedi backend's real-time calls allocate nothing: malloc is interposed in this
// binary and counted around every ControlCycle::step() (read, re-reads, write) with the
// JR3 on, and around writeZero().
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "armd/runtime/control_cycle.hpp"
#include "comedi_test_support.hpp"
#include "sim/sim_config.hpp"

namespace armd::comedi {
namespace {

TEST(ComediBackend, StepAllocatesNothing) {
  for (const char* driver : {"comedi", "ioctl"}) {
    fake::resetDevices();
    fake::FakeDevice& daq = fake::addPci6025e();
    fake::addJr3Pci("/dev/comedi1", 1);
    fake::jr3Module() = fake::FakeJr3Module{};
    LoadedConfig loaded;
    const ComediSettings settings = test::loadSettings(
        &loaded, {"trajectory.phases.1.duration_s=30", "run.control_log_rate_hz=3000", "fts.enabled=true",
                  std::string("hal.jr3.driver=") + driver, "hal.jr3.tare_samples=10",
                  "hal.comedi.heartbeat.enabled=true"});  // the heartbeat's INSN_BITS in every list
    const sim::SimSettings sim_settings = sim::readSimSettings(simSection(loaded), loaded.config);
    fake::setVirtualTimeS(0.0);
    std::string error;
    std::unique_ptr<ComediBackend> hal = openComediBackend(settings, fake::fakeSystemCalls(), &error);
    ASSERT_TRUE(hal) << error;
    test::PlantRig rig(sim_settings, daq);
    SpscQueue<ControlRecord> cq(1 << 12);
    SpscQueue<ParamsRecord> pq(64);
    ControlCycle cycle(loaded.config, *hal, cq, pq);
    ASSERT_TRUE(cycle.configure(&error)) << error;
    cycle.start();
    const std::uint64_t before = armd::test::allocationCount();
    CycleStatus status = CycleStatus::kRunning;
    std::uint64_t steps = 0;
    while (status == CycleStatus::kRunning) {
      if (steps == 20000) daq.counter[12].spike_next_read = 60000;  // exercise a re-read
      {
        armd::test::CountingScope scope;
        status = cycle.step();
      }
      ++steps;
      ControlRecord r;
      while (cq.tryPop(r)) {
      }
      ParamsRecord p;
      while (pq.tryPop(p)) {
      }
      if (status == CycleStatus::kRunning) rig.advance();
    }
    {
      armd::test::CountingScope scope;
      hal->writeZero();
    }
    EXPECT_EQ(status, CycleStatus::kFinished) << driver;
    EXPECT_GT(steps, 90000u) << driver;
    EXPECT_EQ(cycle.stats().encoder_rereads, 1u) << driver;
    EXPECT_EQ(armd::test::allocationCount() - before, 0u) << driver << ": heap allocations in the real-time path";
    EXPECT_GE(daq.dio_transitions[2][0], steps) << driver;  // the heartbeat toggled every cycle
  }
}

}  // namespace
}  // namespace armd::comedi
