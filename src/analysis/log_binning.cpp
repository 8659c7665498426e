#include "analysis/log_binning.hpp"

#include <algorithm>
#include <cmath>

namespace pressrig::analysis {

BinnedSeries log_bin(std::span<const double> t, std::span<const double> value, int per_decade) {
  BinnedSeries out;
  const double bins_per_decade = static_cast<double>(std::max(per_decade, 1));
  const std::size_t n = std::min(t.size(), value.size());
  bool open = false;
  double current_bin = 0.0;
  double sum_log_t = 0.0;
  double sum_value = 0.0;
  std::size_t count = 0;
  auto close_bin = [&] {
    if (count == 0) return;
    out.t.push_back(std::exp(sum_log_t / static_cast<double>(count)));
    out.value.push_back(sum_value / static_cast<double>(count));
    out.count.push_back(count);
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!(t[i] > 0.0) || !std::isfinite(t[i]) || !std::isfinite(value[i])) continue;
    // Bins centred on 10^(k/per_decade), so log-spaced samples taken exactly there sit mid-bin.
    const double bin = std::floor(std::log10(t[i]) * bins_per_decade + 0.5);
    if (!open || bin != current_bin) {
      close_bin();
      open = true;
      current_bin = bin;
      sum_log_t = 0.0;
      sum_value = 0.0;
      count = 0;
    }
    sum_log_t += std::log(t[i]);
    sum_value += value[i];
    ++count;
  }
  close_bin();
  return out;
}

}  // namespace pressrig::analysis
