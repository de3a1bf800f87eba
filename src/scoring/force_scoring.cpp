#include "armd/scoring/force_scoring.hpp"

#include <algorithm>
#include <cmath>

namespace armd {

ForceScoreAccumulator::ForceScoreAccumulator(bool shadow, double rate_hz, double zero_force_below_n, double max_lag_s)
    : shadow_(shadow),
      dt_(1.0 / rate_hz),
      zero_below_(zero_force_below_n),
      max_lag_(static_cast<int>(max_lag_s * rate_hz)),
      ring_(static_cast<std::size_t>(max_lag_ + 1)),
      lag_cost_(static_cast<std::size_t>(max_lag_ + 1), 0.0),
      lag_pairs_(static_cast<std::size_t>(max_lag_ + 1), 0) {
  for (auto& h : histogram_) h.assign(kBins + 1, 0);
}

void ForceScoreAccumulator::add(const EstimateRecord& r) {
  const double* f = shadow_ ? r.f_shadow_n : r.f_main_n;
  const double ref_norm = std::sqrt(r.f_reference_n[0] * r.f_reference_n[0] + r.f_reference_n[1] * r.f_reference_n[1] +
                                    r.f_reference_n[2] * r.f_reference_n[2]);
  const bool zero = ref_norm < zero_below_;
  ++sums_.samples;
  if (zero) ++sums_.zero_force_samples;
  else ++sums_.nonzero_force_samples;
  for (int k = 0; k < 3; ++k) {
    const double e = f[k] - r.f_reference_n[k];
    sums_.rms_n[k] += e * e;
    sums_.max_n[k] = std::max(sums_.max_n[k], std::abs(e));
    if (zero) sums_.zero_force_rms_n[k] += f[k] * f[k];
    else sums_.nonzero_force_rms_n[k] += e * e;
    const double scaled = std::abs(e) / kBinN;
    const std::size_t bin = scaled < kBins ? static_cast<std::size_t>(scaled) : kBins;  // NaN -> overflow
    ++histogram_[k][bin];
  }
  // Lags: pair this estimate with the reference `lag` samples ago, if exactly that long ago.
  const std::size_t slots = ring_.size();
  ring_[count_ % slots] = r;
  for (int lag = 0; lag <= max_lag_ && static_cast<std::size_t>(lag) <= count_; ++lag) {
    const EstimateRecord& then = ring_[(count_ - lag) % slots];
    if (std::abs((r.t_s - then.t_s) - lag * dt_) > 0.25 * dt_) continue;
    double c = 0.0;
    for (int k = 0; k < 3; ++k) c += (f[k] - then.f_reference_n[k]) * (f[k] - then.f_reference_n[k]);
    lag_cost_[lag] += c;
    ++lag_pairs_[lag];
  }
  ++count_;
}

ForceScore ForceScoreAccumulator::result() const {
  ForceScore s = sums_;
  if (s.samples == 0) return s;
  for (int k = 0; k < 3; ++k) {
    s.rms_n[k] = std::sqrt(sums_.rms_n[k] / s.samples);
    s.zero_force_rms_n[k] = s.zero_force_samples ? std::sqrt(sums_.zero_force_rms_n[k] / s.zero_force_samples) : 0.0;
    s.nonzero_force_rms_n[k] =
        s.nonzero_force_samples ? std::sqrt(sums_.nonzero_force_rms_n[k] / s.nonzero_force_samples) : 0.0;
    const double target = 0.95 * s.samples;
    std::uint64_t seen = 0;
    s.p95_n[k] = s.max_n[k];
    for (int b = 0; b < kBins; ++b) {
      seen += histogram_[k][b];
      if (seen >= target) {
        s.p95_n[k] = std::min(s.max_n[k], (b + 1) * kBinN);
        break;
      }
    }
  }
  std::vector<double> cost(lag_cost_.size(), 1e300);
  for (std::size_t l = 0; l < cost.size(); ++l)
    if (lag_pairs_[l]) cost[l] = lag_cost_[l] / lag_pairs_[l];
  const int best = static_cast<int>(std::min_element(cost.begin(), cost.end()) - cost.begin());
  double refined = best;
  if (best > 0 && best < max_lag_) {
    const double a = cost[best - 1], b = cost[best], c = cost[best + 1];
    const double den = a - 2.0 * b + c;
    if (den > 0.0) refined = best + 0.5 * (a - c) / den;
  }
  s.delay_ms = 1e3 * refined * dt_;
  return s;
}

ForceScore scoreForceEstimate(const std::vector<EstimateRecord>& records, bool shadow, double rate_hz,
                              double zero_force_below_n, double max_lag_s) {
  ForceScoreAccumulator acc(shadow, rate_hz, zero_force_below_n, max_lag_s);
  for (const EstimateRecord& r : records) acc.add(r);
  return acc.result();
}

}  // namespace armd
