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
constexpr int kCellBits = 7;
constexpr int kMantissaBits = 52;
constexpr std::uint64_t kMantissaMask = (std::uint64_t{1} << kMantissaBits) - 1;
static_assert((1 << kCellBits) * 0.0218 > 1.0, "one edge per cell at most: 2^(1/32) - 1 = 0.02190");

struct OctaveCell {
  int bin;                      // the bin at the cell's start, 0..31
  std::uint64_t next_mantissa;  // the mantissa of the next bin edge, if inside the cell
};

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

const std::array<OctaveCell, 1 << kCellBits> kOctaveCells = makeOctaveCells();  // at start-up, not in the cycle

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
  // Above 64 w: linear / 64 = m 2^octave, m in [1, 2), from its exponent and mantissa bits.
  // Both bins are computed and one is chosen without a branch (wake-ups near 64 w would
  // mispredict it half the time).
  std::uint64_t bits;
  std::memcpy(&bits, &linear, sizeof bits);
  const int octave = static_cast<int>(bits >> kMantissaBits) - 1023 - 6;  // 64 = 2^6
  const std::uint64_t mantissa = bits & kMantissaMask;
  const OctaveCell& cell = kOctaveCells[static_cast<std::size_t>(mantissa >> (kMantissaBits - kCellBits))];
  const int log_bin = kLinearBins + kBinsPerOctave * octave + cell.bin + (mantissa >= cell.next_mantissa ? 1 : 0);
  const int linear_bin = static_cast<int>(linear);
  const int in_log_bins = linear >= kLinearBins ? 1 : 0;  // a ternary of the bins compiles to a branch
  return linear_bin + in_log_bins * (std::min(log_bin, bins_used_ - 1) - linear_bin);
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
