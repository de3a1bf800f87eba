#include "armd/runtime/timing_histogram.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

namespace armd {

namespace {

// The summary's bin k >= 1 is [8 w 2^((k-1)/4), 8 w 2^(k/4)): above 64 w = 8 w 2^3 its edges
// are every 8th edge of the fine log bins.
constexpr int kSummaryOctavesBelowLog = 3;  // log2(64 / 8)
static_assert(TimingHistogram::kLinearBins == 8 << kSummaryOctavesBelowLog, "the log bins start at 64 w");
static_assert(TimingHistogram::kBinsPerOctave % TimingHistogram::kLogBinsPerOctave == 0,
              "every summary edge is a fine edge");

// The log bins' edges within an octave, 2^(j/32) for j = 0..32.
double octaveEdge(int j) { return std::exp2(static_cast<double>(j) / TimingHistogram::kBinsPerOctave); }

// add() finds the log bin without log2 (a call of 10-20 ns on the cycle's path): the top 7
// bits of the mantissa m in [1, 2) name one of 128 cells; each cell is narrower than a bin
// (1/128 against at least 2^(1/32) - 1 = 0.022), so it holds at most one bin edge, and one
// compare of the mantissa's bits against it gives the bin.
using timing_histogram_detail::kCellBits;
using timing_histogram_detail::kMantissaBits;
using timing_histogram_detail::kMantissaMask;
using timing_histogram_detail::OctaveCell;
static_assert((1 << kCellBits) * 0.0218 > 1.0, "one edge per cell at most: 2^(1/32) - 1 = 0.02190");

std::uint64_t mantissaOf(double m) {
  std::uint64_t bits;
  std::memcpy(&bits, &m, sizeof bits);
  return bits & kMantissaMask;
}

std::array<OctaveCell, 1 << kCellBits> makeOctaveCells() {
  std::array<OctaveCell, 1 << kCellBits> cells{};
  int bin = 0;
  for (int c = 0; c < (1 << kCellBits); ++c) {
    const double start = 1.0 + std::ldexp(c, -kCellBits), end = 1.0 + std::ldexp(c + 1, -kCellBits);
    while (octaveEdge(bin + 1) <= start) ++bin;
    const double next = octaveEdge(bin + 1);
    cells[static_cast<std::size_t>(c)] = {bin, next < end ? mantissaOf(next) : ~std::uint64_t{0}};
  }
  return cells;
}

}  // namespace

// Filled at start-up (static initialisation), never in the cycle.
const std::array<OctaveCell, 1 << kCellBits> timing_histogram_detail::kOctaveCells = makeOctaveCells();

TimingHistogram::TimingHistogram(double resolution_us, double max_us)
    : resolution_us_(resolution_us),
      bins_per_us_(1.0 / resolution_us),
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

double TimingHistogram::lowerEdgeUs(int bin) const {
  if (bin >= bins_used_) return max_us_;
  if (bin <= kLinearBins) return resolution_us_ * bin;
  const int octave = (bin - kLinearBins) / kBinsPerOctave;
  return resolution_us_ * std::ldexp(kLinearBins * octaveEdge((bin - kLinearBins) % kBinsPerOctave), octave);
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
