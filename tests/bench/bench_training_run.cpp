// The whole 600 s training run of config/sim_train.yaml (issue 20), three ways, in one run
// of one binary:
// - BM_TrainingRunPlantAndController: the plant and the adaptive law alone, no logging,
//   no scoring, no estimators or safety: counters -> joint state -> plan -> (2-48) -> volts.
// - BM_TrainingRunArmd: armd itself (runArmd, as `armd --config config/sim_train.yaml`):
//   the whole cycle, the logger thread writing the CSVs, the scoring, summary.json.
//   Its counter ratio_to_plant_and_controller is the wall-time ratio to the first.
// - BM_TrainingRunCycleSteps: ControlCycle::step() through the whole plan with every
//   stream attached (drained outside the timed region): per-cycle compute p50/p99/p99.9.
//   Built against an older tree (without src/scoring) it measures the cycle that still
//   scored itself: the before-and-after of moving scoring out.
#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <vector>

#include "armd/app.hpp"
#include "armd/core/adaptive_controller.hpp"
#include "armd/core/counter_unwrap.hpp"
#include "armd/core/drive_conversion.hpp"
#include "armd/core/joint_state_estimator.hpp"
#include "armd/core/trajectory.hpp"
#include "armd/runtime/control_cycle.hpp"
#include "sim/sim_config.hpp"
#if __has_include("armd/scoring/cycle_scoring.hpp")
#define ARMD_BENCH_SCORE_LOG 1
#endif

namespace armd {
namespace {

inline double nowS() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

const std::string kTrainConfig = std::string(ARMD_SOURCE_DIR) + "/config/sim_train.yaml";

// The plant and the controller only, over the same plan.
double plantAndControllerRunS(std::uint64_t* cycles_out) {
  LoadedConfig loaded;
  loadConfig(kTrainConfig, {}, &loaded);
  const Config& cfg = loaded.config;
  sim::SimBackend hal(sim::readSimSettings(simSection(loaded), cfg));
  AdaptiveController controller;
  controller.configure(cfg.controller);
  controller.setAHat(cfg.initial_a_hat);
  JointStateEstimator estimator;
  estimator.configure(cfg.state);
  TrajectoryGenerator trajectory;
  trajectory.configure(cfg.plan);
  CounterUnwrapper unwrap[kJoints] = {CounterUnwrapper(cfg.arm.counter_bits), CounterUnwrapper(cfg.arm.counter_bits)};
  const double t_start = nowS();
  RawInputs in;
  hal.read(in);
  for (int i = 0; i < kJoints; ++i) unwrap[i].reset(in.counter[i]);
  estimator.reset(cfg.arm.home_position_rad);
  trajectory.start(0.0, cfg.arm.home_position_rad);
  Vec2 last_time = in.sample_time_s;
  const double t0 = in.sample_time_s[0];
  std::uint64_t cycles = 0;
  for (;;) {
    hal.read(in);
    Vec2 q, dt;
    for (int i = 0; i < kJoints; ++i) {
      q[i] = cfg.arm.home_position_rad[i] + countsToRad(cfg.arm.drive[i], unwrap[i].update(in.counter[i]));
      dt[i] = in.sample_time_s[i] - last_time[i];
    }
    last_time = in.sample_time_s;
    estimator.update(q, dt);
    const TrajectorySample traj = trajectory.sample(in.sample_time_s[0] - t0);
    if (traj.phase == -1) break;
    JointState state;
    state.q = estimator.q();
    state.dq = estimator.dq();
    state.dt_s = dt;
    const ControlOutput out = controller.update(state, traj.desired, traj.spec->mode, traj.spec->adapts());
    Vec2 volts;
    for (int i = 0; i < kJoints; ++i) volts[i] = torqueToVolts(cfg.arm.drive[i], out.torque_nm[i]).volts;
    hal.write(volts);
    ++cycles;
  }
  *cycles_out = cycles;
  benchmark::DoNotOptimize(controller.aHat());
  return nowS() - t_start;
}

double armdRunS() {
  const std::string dir = "/tmp/armd_bench_training_run_" + std::to_string(getpid());
  CliOptions options;
  options.config_paths = {kTrainConfig};
  options.log_dir = dir;
  options.replace_outputs = true;
  spdlog::set_level(spdlog::level::warn);
  const double t_start = nowS();
  const int code = runArmd(options);
  const double wall_s = nowS() - t_start;
  spdlog::set_level(spdlog::level::info);
  std::filesystem::remove_all(dir);
  return code == kExitCompleted ? wall_s : -1.0;
}

void BM_TrainingRunPlantAndController(benchmark::State& state) {
  std::uint64_t cycles = 0;
  double s = 0.0;
  for (auto _ : state) {
    s = plantAndControllerRunS(&cycles);
    state.SetIterationTime(s);
  }
  state.counters["wall_s"] = s;
  state.counters["cycles"] = static_cast<double>(cycles);
}
BENCHMARK(BM_TrainingRunPlantAndController)->UseManualTime()->Iterations(3)->Unit(benchmark::kMillisecond);

void BM_TrainingRunArmd(benchmark::State& state) {
  // Interleaved with the minimal run, so that both see the same machine.
  double armd_sum = 0.0, minimal_sum = 0.0;
  int n = 0;
  for (auto _ : state) {
    std::uint64_t cycles = 0;
    minimal_sum += plantAndControllerRunS(&cycles);
    const double s = armdRunS();
    if (s < 0.0) {
      state.SkipWithError("armd --config config/sim_train.yaml did not complete");
      return;
    }
    armd_sum += s;
    ++n;
    state.SetIterationTime(s);
  }
  state.counters["armd_wall_s"] = armd_sum / n;
  state.counters["plant_and_controller_wall_s"] = minimal_sum / n;
  state.counters["ratio_to_plant_and_controller"] = armd_sum / minimal_sum;
}
BENCHMARK(BM_TrainingRunArmd)->UseManualTime()->Iterations(3)->Unit(benchmark::kMillisecond);

void BM_TrainingRunCycleSteps(benchmark::State& state) {
  LoadedConfig loaded;
  loadConfig(kTrainConfig, {}, &loaded);
  std::vector<double> ns;
  ns.reserve(2000000);
  for (auto _ : state) {
    sim::SimBackend hal(sim::readSimSettings(simSection(loaded), loaded.config));
    SpscQueue<ControlRecord> control_queue(1 << 14);
    SpscQueue<ParamsRecord> params_queue(64);
    SpscQueue<EstimateRecord> estimate_queue(1 << 14);
    SpscQueue<CollisionEvent> events(256);
    ControlCycle cycle(loaded.config, hal, control_queue, params_queue);
    cycle.setEstimateLog(&estimate_queue);
    cycle.setCollisionLog(&events);
#ifdef ARMD_BENCH_SCORE_LOG
    SpscQueue<CycleScoreRecord> score_queue(1 << 12);
    SpscQueue<ParamsRecord> score_models(16);
    cycle.setScoreLog(&score_queue, &score_models);
#endif
    std::string error;
    if (!cycle.configure(&error)) {
      state.SkipWithError(error.c_str());
      return;
    }
    cycle.start();
    ns.clear();
    const double t_run = nowS();
    double paused_s = 0.0;
    for (std::uint64_t n = 1;; ++n) {
      const double t0 = nowS();
      const CycleStatus s = cycle.step();
      ns.push_back(1e9 * (nowS() - t0));
      if (s != CycleStatus::kRunning) break;
      if ((n & 1023) == 0) {  // the logger's share, outside the measured steps
        const double p0 = nowS();
        ControlRecord r;
        while (control_queue.tryPop(r)) {
        }
        ParamsRecord p;
        while (params_queue.tryPop(p)) {
        }
        EstimateRecord e;
        while (estimate_queue.tryPop(e)) {
        }
        CollisionEvent ev;
        while (events.tryPop(ev)) {
        }
#ifdef ARMD_BENCH_SCORE_LOG
        CycleScoreRecord sr;
        while (score_queue.tryPop(sr)) {
        }
        while (score_models.tryPop(p)) {
        }
#endif
        paused_s += nowS() - p0;
      }
    }
    state.SetIterationTime(nowS() - t_run - paused_s);
  }
  std::sort(ns.begin(), ns.end());
  auto at = [&](double p) { return ns[static_cast<std::size_t>(p * static_cast<double>(ns.size() - 1))]; };
  state.counters["cycles"] = static_cast<double>(ns.size());
  state.counters["p50_ns"] = at(0.50);
  state.counters["p99_ns"] = at(0.99);
  state.counters["p999_ns"] = at(0.999);
  state.counters["max_ns"] = ns.back();
}
BENCHMARK(BM_TrainingRunCycleSteps)->UseManualTime()->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace armd

BENCHMARK_MAIN();
