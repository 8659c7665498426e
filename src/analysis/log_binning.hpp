// Thinning of a time series to log-spaced bins, so that every decade of time weighs the same in a fit.
//
// Lifecycle: stateless pure function, safe from any thread. A hold recorded log-spaced comes out nearly
// unchanged (about one sample per bin); a hold recorded at a uniform rate, where the last decade would
// otherwise hold 90% of the points, is averaged down to `per_decade` points per decade.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace pressrig::analysis {

struct BinnedSeries {
  std::vector<double> t;      // geometric mean time of the samples in each bin (s)
  std::vector<double> value;  // arithmetic mean of the values in each bin
  std::vector<std::size_t> count;
};

// Bins the points with t > 0 and finite t and value into bins of equal width in log10(t), `per_decade` per
// decade, centred on 10^(k / per_decade); empty bins are dropped. Points with t <= 0 or non-finite entries
// are skipped. `t` must be sorted ascending; `per_decade` < 1 is taken as 1.
BinnedSeries log_bin(std::span<const double> t, std::span<const double> value, int per_decade);

}  // namespace pressrig::analysis
