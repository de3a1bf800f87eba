// Per-cycle compute time (Google Benchmark): the control law alone, the whole cycle with
// the plant excluded (a HAL that replays fixed readings) and with the simulated plant.
// Besides the mean, each benchmark reports the p50/p99/p99.9 of individual iterations,
// timed with CLOCK_MONOTONIC (about 20 ns of that is the clock itself).
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "armd/core/adaptive_controller.hpp"
#include "armd/core/admittance.hpp"
#include "armd/core/arm_model.hpp"
#include "armd/core/force_estimation.hpp"
#include "armd/runtime/control_cycle.hpp"
#include "armd/runtime/timing_histogram.hpp"
#include "sim/sim_config.hpp"
#ifdef ARMD_BENCH_MUJOCO
#include "mujoco/mujoco_config.hpp"
#endif

namespace armd {
namespace {

inline double nowNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return 1e9 * static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec);
}

// Collects per-iteration times and publishes percentiles as counters.
class Percentiles {
 public:
  explicit Percentiles(std::size_t reserve) { samples_.reserve(reserve); }
  void add(double ns) {
    if (samples_.size() < samples_.capacity()) samples_.push_back(ns);
  }
  void publish(benchmark::State& state) {
    std::sort(samples_.begin(), samples_.end());
    auto at = [&](double p) { return samples_.empty() ? 0.0 : samples_[static_cast<std::size_t>(p * (samples_.size() - 1))]; };
    state.counters["p50_ns"] = at(0.50);
    state.counters["p99_ns"] = at(0.99);
    state.counters["p999_ns"] = at(0.999);
    state.counters["max_ns"] = samples_.empty() ? 0.0 : samples_.back();
  }

 private:
  std::vector<double> samples_;
};

LoadedConfig trainingConfig(bool with_estimator = false) {
  LoadedConfig loaded;
  std::vector<std::string> sets = {"trajectory.phases.1.duration_s=100000"};
  if (with_estimator) sets.push_back("estimator.enabled=true");
  loadConfig(std::string(ARMD_SOURCE_DIR) + "/config/sim_train.yaml", sets, &loaded);
  return loaded;
}

void BM_ControlLaw(benchmark::State& state) {
  AdaptiveController c;
  ControllerSettings s;
  c.configure(s);
  c.setAHat(nominalParameters());
  JointState st;
  st.dt_s = Vec2(1.0 / 3000, 1.0 / 3000);
  DesiredState d;
  Percentiles pct(2000000);
  double t = 0.0;
  for (auto _ : state) {
    t += 1.0 / 3000;
    st.q = Vec2(-1.1 + 0.5 * std::sin(t), -3.1 + 0.3 * std::cos(t));
    st.dq = Vec2(0.5 * std::cos(t), -0.3 * std::sin(t));
    d.q = st.q + Vec2(1e-4, -1e-4);
    const double t0 = nowNs();
    ControlOutput out = c.update(st, d, ControlMode::kTrain, true);
    benchmark::DoNotOptimize(out);
    pct.add(nowNs() - t0);
  }
  pct.publish(state);
}
BENCHMARK(BM_ControlLaw);

// Replays the readings of a resting arm: the cycle's own work without any physics.
class ReplayHal final : public Hal {
 public:
  const char* name() const override { return "replay"; }
  HalResult read(RawInputs& in) noexcept override {
    time_s_ += 1.0 / 3000;
    in.counter = {{1000u + static_cast<std::uint32_t>(tick_ & 1), 2000u}};
    in.monitor_volts = Vec2(0.1, -0.05);
    in.sample_time_s = Vec2(time_s_, time_s_);
    ++tick_;
    return HalResult::success();
  }
  HalResult rereadCounter(int, std::uint32_t& raw) noexcept override {
    raw = 1000u;
    return HalResult::success();
  }
  HalResult write(const Vec2& v) noexcept override {
    benchmark::DoNotOptimize(v);
    return HalResult::success();
  }
  void writeZero() noexcept override {}

 private:
  double time_s_ = 0.0;
  std::uint64_t tick_ = 0;
};

// Times cycle.step() on `loaded` over `hal`; the logger's share (draining the queues) is
// outside the timed region. A replayed arm cannot follow the plan, so the cycle's safety
// stops it (a saturated output after about 0.6 s of training): the stopping step is not
// counted, and the cycle is started again outside the timed region, so that only running
// cycles are timed. Returns the number of such restarts (counter "restarts").
int timeCycleSteps(benchmark::State& state, const LoadedConfig& loaded, Hal& hal) {
  SpscQueue<ControlRecord> control_queue(1 << 14);
  SpscQueue<ParamsRecord> params_queue(64);
  ControlCycle cycle(loaded.config, hal, control_queue, params_queue);
  std::string error;
  cycle.configure(&error);
  cycle.start();
  Percentiles pct(2000000);
  std::uint64_t n = 0;
  int restarts = 0;
  const auto drainQueues = [&] {
    ControlRecord r;
    while (control_queue.tryPop(r)) {
    }
    ParamsRecord p;
    while (params_queue.tryPop(p)) {
    }
  };
  for (auto _ : state) {
    const double t0 = nowNs();
    const CycleStatus s = cycle.step();
    const double t1 = nowNs();
    benchmark::DoNotOptimize(s);
    if (s != CycleStatus::kRunning) {
      state.PauseTiming();
      drainQueues();
      cycle.start();
      ++restarts;
      state.ResumeTiming();
      continue;
    }
    pct.add(t1 - t0);
    if ((++n & 1023) == 0) {
      state.PauseTiming();
      drainQueues();
      state.ResumeTiming();
    }
  }
  pct.publish(state);
  state.counters["restarts"] = restarts;
  return restarts;
}

template <typename MakeHal>
void runCycleBenchmark(benchmark::State& state, MakeHal make_hal, bool with_estimator = false) {
  LoadedConfig loaded = trainingConfig(with_estimator);
  auto hal = make_hal(loaded);
  timeCycleSteps(state, loaded, *hal);
}

void BM_CyclePlantExcluded(benchmark::State& state) {
  runCycleBenchmark(state, [](LoadedConfig&) { return std::make_unique<ReplayHal>(); });
}
BENCHMARK(BM_CyclePlantExcluded);

// The histogram the real-time loop used before issue 27 (8617f98's, its add() as it was, and
// not inlined: it was in its own file): 100k linear uint64_t bins, 800 kB each. Kept here
// only as the reference for the next benchmark.
class LinearHistogramBefore27 {
 public:
  LinearHistogramBefore27(double bin_us, double max_us)
      : bin_us_(bin_us), bins_(static_cast<std::size_t>(std::ceil(max_us / bin_us)), 0) {}
  __attribute__((noinline)) void add(double us) noexcept {
    ++count_;
    if (us > max_us_seen_) max_us_seen_ = us;
    if (!(us >= 0.0)) us = 0.0;
    const std::size_t bin = static_cast<std::size_t>(us / bin_us_);
    if (bin >= bins_.size()) {
      ++overflow_;
    } else {
      ++bins_[bin];
    }
  }

 private:
  double bin_us_;
  std::vector<std::uint64_t> bins_;
  std::uint64_t overflow_ = 0, count_ = 0;
  double max_us_seen_ = 0.0;
};

// The cycle with the real-time loop's timing bookkeeping (issue 27): step() and the two
// histogram adds RealtimeLoop makes after it (wake-up latency: a VM-like log-normal
// sequence around 31 us; compute: the previous iteration's time), timed together.
template <typename Histogram>
void BM_CyclePlantExcludedWithLoopHistograms(benchmark::State& state) {
  LoadedConfig loaded = trainingConfig();
  sim::SimBackend hal(sim::readSimSettings(simSection(loaded), loaded.config));
  SpscQueue<ControlRecord> control_queue(1 << 14);
  SpscQueue<ParamsRecord> params_queue(64);
  ControlCycle cycle(loaded.config, hal, control_queue, params_queue);
  std::string error;
  cycle.configure(&error);
  cycle.start();
  Histogram wakeup_us(0.5, 50000.0), compute_us(0.05, 5000.0);  // as in realtime_loop.hpp
  std::vector<double> wakeups_us(4096);
  std::mt19937_64 rng(27);
  std::lognormal_distribution<double> latency(std::log(31.0), 0.5);
  for (double& us : wakeups_us) us = latency(rng);
  Percentiles pct(2000000);
  std::uint64_t n = 0;
  double last_ns = 0.0;
  for (auto _ : state) {
    const double t0 = nowNs();
    const CycleStatus s = cycle.step();
    wakeup_us.add(wakeups_us[n & 4095]);
    compute_us.add(last_ns * 1e-3);
    last_ns = nowNs() - t0;
    pct.add(last_ns);
    benchmark::DoNotOptimize(s);
    if ((++n & 1023) == 0) {  // the logger's share, outside the timed region
      state.PauseTiming();
      ControlRecord r;
      while (control_queue.tryPop(r)) {
      }
      ParamsRecord p;
      while (params_queue.tryPop(p)) {
      }
      state.ResumeTiming();
    }
  }
  benchmark::DoNotOptimize(wakeup_us);
  benchmark::DoNotOptimize(compute_us);
  pct.publish(state);
}
BENCHMARK_TEMPLATE(BM_CyclePlantExcludedWithLoopHistograms, LinearHistogramBefore27);
BENCHMARK_TEMPLATE(BM_CyclePlantExcludedWithLoopHistograms, TimingHistogram);

void BM_CyclePlantIncluded(benchmark::State& state) {
  runCycleBenchmark(state, [](LoadedConfig& loaded) {
    return std::make_unique<sim::SimBackend>(sim::readSimSettings(simSection(loaded), loaded.config));
  });
}
BENCHMARK(BM_CyclePlantIncluded);

#ifdef ARMD_BENCH_MUJOCO
// The training cycle on the MuJoCo plant (config/mujoco_train.yaml's plant and sensor path):
// 600 s of training at 3 kHz is 1.8e6 of these.
void BM_CycleMujocoPlantIncluded(benchmark::State& state) {
  runCycleBenchmark(state, [](LoadedConfig&) {
    LoadedConfig mj;
    const std::string src = ARMD_SOURCE_DIR;
    loadConfig(src + "/config/mujoco_train.yaml", {"mujoco.model=" + src + "/config/mujoco/pitch_roll.xml"}, &mj);
    const mujoco::MujocoPlant plant = mujoco::readMujocoSettings(mujocoSection(mj), simSection(mj), mj.config);
    return std::make_unique<mujoco::MujocoBackend>(plant.settings);
  });
}
BENCHMARK(BM_CycleMujocoPlantIncluded);
#endif

// Both force estimators and their post-processing, as run every cycle.
void BM_ForceEstimators(benchmark::State& state) {
  AdaptiveController c;
  c.configure(ControllerSettings{});
  c.setAHat(nominalParameters());
  const LearnedModel model{&c};
  ResidualEstimator residual;
  residual.configure(EllipticSpec{}, 3000.0);
  MomentumObserver momentum;
  momentum.configure(MomentumObserverSettings{}, 3000.0);
  EstimatePostprocessor post_main, post_shadow;
  PostprocessSettings post;
  post.threshold.enabled = true;
  post.average.enabled = true;
  post_main.configure(post, 3000.0);
  post_shadow.configure(post, 3000.0);
  const LinkLengths links;
  Percentiles pct(2000000);
  double t = 0.0;
  const Vec2 dt = Vec2::Constant(1.0 / 3000);
  for (auto _ : state) {
    t += 1.0 / 3000;
    const Vec2 q(-0.6 + 0.4 * std::sin(t), -3.1 + 0.4 * std::cos(t));
    const Vec2 dq(0.4 * std::cos(t), -0.4 * std::sin(t));
    const Vec2 tau(1.0 + 0.1 * std::sin(3 * t), 0.5);
    const double t0 = nowNs();
    const Mat32 j = translationalJacobian(links, q);
    const Vec2 r1 = residual.update(model, q, dq, Vec2(0.1, -0.1), tau);
    const Vec2 r2 = momentum.update(model, q, dq, tau, dt);
    EstimateStages a = post_main.update(r1, dq, j);
    EstimateStages b = post_shadow.update(r2, dq, j);
    pct.add(nowNs() - t0);
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(b);
  }
  pct.publish(state);
}
BENCHMARK(BM_ForceEstimators);

// The admittance loop alone, engaged under a push.
void BM_Admittance(benchmark::State& state) {
  Admittance a;
  a.configure(AdmittanceSettings{});
  DesiredState nominal;
  nominal.q = Vec2(0.0, -3.1);
  a.reset(nominal);
  Percentiles pct(2000000);
  double t = 0.0;
  for (auto _ : state) {
    t += 1.0 / 3000;
    nominal.q = Vec2(0.1 * std::sin(t), -3.1 + 0.1 * std::cos(t));
    const double t0 = nowNs();
    AdmittanceOutput out = a.update(nominal, Vec3(0.0, 6.0, 2.0), true, 1.0 / 3000);
    pct.add(nowNs() - t0);
    benchmark::DoNotOptimize(out);
  }
  pct.publish(state);
}
BENCHMARK(BM_Admittance);

void BM_CyclePlantExcludedWithEstimators(benchmark::State& state) {
  runCycleBenchmark(state, [](LoadedConfig&) { return std::make_unique<ReplayHal>(); }, true);
}
BENCHMARK(BM_CyclePlantExcludedWithEstimators);

// Issue 28's cost line: the rig's training cycle with both estimators (config/train.yaml
// composed with config/plants/rig_like_lugre.yaml, estimator on), with the velocity-only
// hinge terms and with the path model as `armd identify --presliding` writes it for that
// plant (presliding 5e-5 / 1e-4 rad, law on the nominal path), on the simulated LuGre
// plant with its JR3: the same plant work in both, so their difference is the model's
// cost (the direction states of both paths updated, exp() included, on every cycle the
// joints move).
void runRigCycleBenchmark(benchmark::State& state, bool path_model) {
  std::vector<std::string> sets = {"estimator.enabled=true"};
  if (path_model) {
    sets.push_back("controller.hinge.presliding_rad=[5e-5, 1e-4]");
    sets.push_back("controller.hinge.feedforward=desired");
  }
  const std::string dir = std::string(ARMD_SOURCE_DIR) + "/config/";
  LoadedConfig loaded;
  loadConfig({dir + "train.yaml", dir + "plants/rig_like_lugre.yaml"}, sets, &loaded);
  sim::SimBackend hal(sim::readSimSettings(simSection(loaded), loaded.config));
  // On the simulated plant the cycle never stops: a restart would mean a fault to look at.
  if (timeCycleSteps(state, loaded, hal) > 0) state.SkipWithError("the cycle stopped on the simulated plant");
}
void BM_RigCycleWithEstimatorsVelocityOnlyHinge(benchmark::State& state) { runRigCycleBenchmark(state, false); }
void BM_RigCycleWithEstimatorsPathModel(benchmark::State& state) { runRigCycleBenchmark(state, true); }
BENCHMARK(BM_RigCycleWithEstimatorsVelocityOnlyHinge);
BENCHMARK(BM_RigCycleWithEstimatorsPathModel);

}  // namespace
}  // namespace armd

BENCHMARK_MAIN();
