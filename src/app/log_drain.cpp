#include "log_drain.hpp"

#include <spdlog/spdlog.h>

#include <chrono>

#include "armd/runtime/learned_params.hpp"

namespace armd {

LogDrain::LogDrain(const std::string& dir, const Config& cfg, LogQueues& queues)
    : dir_(dir),
      cfg_(cfg),
      queues_(queues),
      main_score_(false, cfg.estimator.score_rate_hz, cfg.estimator.zero_force_below_n),
      shadow_score_(true, cfg.estimator.score_rate_hz, cfg.estimator.zero_force_below_n) {
  // Fixed memory for the scoring of the compliance loop, so a long run stays flat.
  if (cfg.compliance.enabled) compliance_.reserve(kMaxComplianceRecords);
  for (int i = 0; i < kJoints; ++i) {
    lattice_[i] = cfg.controller.rbf[i];
    node_count_[i] = lattice_[i].nodeCount();
  }
  control_csv_.open(dir + "control.csv", controlCsvHeader());
  params_csv_.open(dir + "params.csv", paramsCsvHeader(lattice_));
}

void LogDrain::drainOnce() {
  ControlRecord rec;
  while (queues_.control.tryPop(rec)) control_csv_.writeControl(rec);
  ParamsRecord prec;
  while (queues_.params.tryPop(prec)) {
    params_csv_.writeParams(prec, node_count_);
    if (prec.save_request) saveSnapshot(prec);
  }
  EstimateRecord erec;
  while (queues_.estimates.tryPop(erec)) {
    main_score_.add(erec);
    shadow_score_.add(erec);
    ++estimate_samples_;
  }
  ComplianceRecord crec;
  while (queues_.compliance.tryPop(crec)) {
    if (compliance_.size() < kMaxComplianceRecords) compliance_.push_back(crec);
    else ++compliance_dropped_;
  }
}

void LogDrain::startThread(double period_ms) {
  running_.store(true);
  thread_ = std::thread([this, period_ms] {
    while (running_.load()) {
      drainOnce();
      std::this_thread::sleep_for(std::chrono::microseconds(static_cast<long>(period_ms * 1000)));
    }
    drainOnce();
  });
}

void LogDrain::stopThread() {
  if (thread_.joinable()) {
    running_.store(false);
    thread_.join();
  }
}

void LogDrain::flush() {
  control_csv_.flush();
  params_csv_.flush();
}

// save-params: the snapshot the control thread took, written as learned parameters.
void LogDrain::saveSnapshot(const ParamsRecord& r) {
  LearnedParams p;
  for (int k = 0; k < kParams; ++k) p.a_hat[k] = r.a_hat[k];
  for (int i = 0; i < kJoints; ++i) {
    p.lattice[i] = lattice_[i];
    p.rbf[i].assign(r.rbf[i], r.rbf[i] + node_count_[i]);
    p.hinge[i][0] = r.hinge[i][0];
    p.hinge[i][1] = r.hinge[i][1];
  }
  p.source_config = cfg_.source_file;
  p.armd_version = ARMD_VERSION;
  try {
    saveLearnedParams(dir_ + "learned_params.yaml", p);
    if (!cfg_.params.save.empty()) saveLearnedParams(cfg_.params.save, p);
    spdlog::info("save-params: learned parameters at t = {:.3f} s written to {}learned_params.yaml", r.t_s, dir_);
    ++saved_;
  } catch (const std::exception& e) {
    spdlog::error("save-params failed: {}", e.what());
  }
}

}  // namespace armd
