#include "armd/runtime/timing_histogram.hpp"

#include <algorithm>
#include <cmath>

namespace armd {

namespace {

// The summary's bin k >= 1 is [8 w 2^((k-1)/4), 8 w 2^(k/4)): above 64 w = 8 w 2^3 its edges
// are every 8th edge of the fine log bins.
constexpr int kSummaryOctavesBelowLog = 3;  // log2(64 / 8)
static_assert(TimingHistogram::kLinearBins == 8 << kSummaryOctavesBelowLog, "the log bins start at 64 w");
static_assert(TimingHistogram::kBinsPerOctave % TimingHistogram::kLogBinsPerOctave == 0,
              "every summary edge is a fine edge");

}  // namespace

TimingHistogram::TimingHistogram(double resolution_us, double max_us)
    : resolution_us_(resolution_us),
      max_us_(std::min(max_us, resolution_us * kLinearBins * std::exp2(kMaxOctaves))),
      bins_used_(0) {
  const double ratio = max_us_ / resolution_us_;
  if (ratio <= kLinearBins) {
    bins_used_ = std::max(1, static_cast<int>(std::ceil(ratio)));
  } else {
    const int log_bins = static_cast<int>(std::ceil(kBinsPerOctave * std::log2(ratio / kLinearBins)));
    bins_used_ = std::min(kMaxBins, kLinearBins + log_bins);
  }
}

int TimingHistogram::binOf(double us) const noexcept {
  if (!(us < max_us_)) return bins_used_;  // the overflow (NaN is mapped to 0 by add())
  const double linear = us / resolution_us_;
  if (linear < kLinearBins) return static_cast<int>(linear);
  const int bin = kLinearBins + static_cast<int>(kBinsPerOctave * std::log2(linear / kLinearBins));
  return std::min(std::max(bin, kLinearBins), bins_used_ - 1);
}

void TimingHistogram::add(double us) noexcept {
  ++count_;
  if (us > max_us_seen_) max_us_seen_ = us;
  if (!(us >= 0.0)) us = 0.0;
  sum_us_ += us;
  ++counts_[static_cast<std::size_t>(binOf(us))];
}

double TimingHistogram::lowerEdgeUs(int bin) const {
  if (bin >= bins_used_) return max_us_;
  if (bin <= kLinearBins) return resolution_us_ * bin;
  return resolution_us_ * kLinearBins * std::exp2(static_cast<double>(bin - kLinearBins) / kBinsPerOctave);
}

double TimingHistogram::binWidthUs(double us) const {
  const int bin = binOf(us >= 0.0 ? us : 0.0);
  return bin == bins_used_ ? INFINITY : lowerEdgeUs(bin + 1) - lowerEdgeUs(bin);
}

double TimingHistogram::percentile(double p) const {
  if (count_ == 0) return 0.0;
  const double target = p / 100.0 * static_cast<double>(count_);
  std::uint64_t seen = 0;
  for (int bin = 0; bin < bins_used_; ++bin) {
    seen += counts_[static_cast<std::size_t>(bin)];
    if (static_cast<double>(seen) >= target && seen > 0) return std::min(lowerEdgeUs(bin + 1), max_us_seen_);
  }
  return max_us_seen_;
}

// Linear bin i goes by its lower edge i w (as the 0.05 us bins did before issue 27).
int TimingHistogram::summaryBinOf(int bin) {
  if (bin < 8) return 0;
  if (bin < kLinearBins) return 1 + static_cast<int>(std::floor(kLogBinsPerOctave * std::log2(bin / 8.0)));
  return 1 + kLogBinsPerOctave * kSummaryOctavesBelowLog + (bin - kLinearBins) / (kBinsPerOctave / kLogBinsPerOctave);
}

TimingHistogram::LogBins TimingHistogram::logBins() const {
  // Summary bin 0 = [0, 8 w); bin k >= 1 = [8 w 2^((k-1)/n), 8 w 2^(k/n)); the last regular
  // one ends at max_us_, the overflow bin after it.
  const auto lowerEdge = [this](std::size_t k) {
    return k == 0 ? 0.0 : 8.0 * resolution_us_ * std::exp2(static_cast<double>(k - 1) / kLogBinsPerOctave);
  };
  std::vector<std::uint64_t> coarse(static_cast<std::size_t>(summaryBinOf(bins_used_ - 1)) + 2, 0);
  for (int bin = 0; bin < bins_used_; ++bin) coarse[static_cast<std::size_t>(summaryBinOf(bin))] += counts_[bin];
  coarse.back() += counts_[static_cast<std::size_t>(bins_used_)];
  LogBins out;
  std::size_t first = 0, last = coarse.size();
  while (first < coarse.size() && coarse[first] == 0) ++first;
  while (last > first && coarse[last - 1] == 0) --last;
  for (std::size_t k = first; k < last; ++k) {
    const bool overflow = k + 1 == coarse.size(), last_regular = k + 2 == coarse.size();
    out.lower_us.push_back(overflow ? max_us_ : lowerEdge(k));
    out.upper_us.push_back(overflow ? INFINITY : last_regular ? max_us_ : lowerEdge(k + 1));
    out.count.push_back(coarse[k]);
  }
  return out;
}

}  // namespace armd
