#include "armd/runtime/timing_histogram.hpp"

#include <cmath>

namespace armd {

TimingHistogram::TimingHistogram(double bin_us, double max_us)
    : bin_us_(bin_us), bins_(static_cast<std::size_t>(std::ceil(max_us / bin_us)), 0) {}

void TimingHistogram::add(double us) noexcept {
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

double TimingHistogram::percentile(double p) const {
  if (count_ == 0) return 0.0;
  const double target = p / 100.0 * static_cast<double>(count_);
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i];
    if (static_cast<double>(seen) >= target && seen > 0) {
      const double edge = (static_cast<double>(i) + 1.0) * bin_us_;
      return edge < max_us_seen_ ? edge : max_us_seen_;
    }
  }
  return max_us_seen_;
}

std::uint64_t TimingHistogram::countAbove(double us) const {
  std::uint64_t n = overflow_;
  for (std::size_t i = static_cast<std::size_t>(us / bin_us_); i < bins_.size(); ++i) n += bins_[i];
  return n;
}

TimingHistogram::LogBins TimingHistogram::logBins() const {
  // Bin 0 = [0, 8 w); bin k >= 1 = [8 w 2^((k-1)/n), 8 w 2^(k/n)); fine bin i goes by its
  // lower edge i w.
  const auto binOf = [](std::size_t i) {
    if (i < 8) return std::size_t{0};
    return 1 + static_cast<std::size_t>(std::floor(kLogBinsPerOctave * std::log2(static_cast<double>(i) / 8.0)));
  };
  const auto lowerEdge = [this](std::size_t k) {
    return k == 0 ? 0.0 : 8.0 * bin_us_ * std::exp2(static_cast<double>(k - 1) / kLogBinsPerOctave);
  };
  std::vector<std::uint64_t> coarse(binOf(bins_.size() - 1) + 2, 0);  // + the overflow bin
  for (std::size_t i = 0; i < bins_.size(); ++i) coarse[binOf(i)] += bins_[i];
  coarse.back() += overflow_;
  LogBins out;
  std::size_t first = 0, last = coarse.size();
  while (first < coarse.size() && coarse[first] == 0) ++first;
  while (last > first && coarse[last - 1] == 0) --last;
  for (std::size_t k = first; k < last; ++k) {
    out.lower_us.push_back(k + 1 == coarse.size() ? bin_us_ * static_cast<double>(bins_.size()) : lowerEdge(k));
    out.upper_us.push_back(k + 1 >= coarse.size() - 1 ? (k + 1 == coarse.size() ? INFINITY : bin_us_ * static_cast<double>(bins_.size()))
                                                      : lowerEdge(k + 1));
    out.count.push_back(coarse[k]);
  }
  return out;
}

}  // namespace armd
