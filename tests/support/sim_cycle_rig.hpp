// A ControlCycle on the simulated arm, built from a shipped config and --set overrides, to
// be stepped in virtual time by a test (which drains the queues as the logger would).
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "armd/runtime/control_cycle.hpp"
#include "sim/sim_backend.hpp"
#include "sim/sim_config.hpp"
#include "test_util.hpp"

namespace armd::test {

struct SimCycleRig {
  LoadedConfig loaded;
  std::unique_ptr<sim::SimBackend> hal;
  SpscQueue<ControlRecord> control_queue{1 << 16};
  SpscQueue<ParamsRecord> params_queue{64};
  std::unique_ptr<ControlCycle> cycle;

  SimCycleRig(const std::string& config, const std::vector<std::string>& sets) {
    loadConfig(sourcePath(config), sets, &loaded);
    hal = std::make_unique<sim::SimBackend>(sim::readSimSettings(simSection(loaded), loaded.config));
    cycle = std::make_unique<ControlCycle>(loaded.config, *hal, control_queue, params_queue);
    std::string error;
    EXPECT_TRUE(cycle->configure(&error)) << error;
    cycle->start();
  }
};

}  // namespace armd::test
