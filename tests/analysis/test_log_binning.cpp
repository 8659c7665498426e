#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "analysis/log_binning.hpp"

namespace pressrig::analysis {
namespace {

TEST(LogBinning, UniformSamplesBecomeLogSpaced) {
  std::vector<double> t, v;
  for (int i = 10; i <= 100000; ++i) {  // 10 ms .. 100 s every 1 ms: every bin is populated
    t.push_back(1e-3 * i);
    v.push_back(std::log(t.back()));
  }
  const BinnedSeries binned = log_bin(t, v, 10);
  // Four decades at 10 per decade, plus the half bins at both ends.
  EXPECT_EQ(binned.t.size(), 41u);
  for (std::size_t i = 1; i < binned.t.size(); ++i) {
    EXPECT_GT(binned.t[i], binned.t[i - 1]);
    // The mean of ln t is ln of the geometric-mean time.
    EXPECT_NEAR(binned.value[i], std::log(binned.t[i]), 1e-9);
  }
  EXPECT_GT(binned.count.back(), binned.count.front());
}

TEST(LogBinning, LogSpacedSamplesKeepOnePerBin) {
  std::vector<double> t, v;
  for (int k = 0; k <= 100; ++k) {  // what a hold recorded at 20 per decade from 1 ms looks like
    t.push_back(1e-3 * std::pow(10.0, k / 20.0));
    v.push_back(k);
  }
  const BinnedSeries binned = log_bin(t, v, 20);
  ASSERT_EQ(binned.t.size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ(binned.count[i], 1u);
    EXPECT_NEAR(binned.t[i], t[i], 1e-12 * t[i]);
    EXPECT_EQ(binned.value[i], v[i]);
  }
}

TEST(LogBinning, SkipsNonPositiveTimesAndNonFiniteValues) {
  const std::vector<double> t{-1.0, 0.0, 1.0, 10.0, std::nan(""), 100.0};
  const std::vector<double> v{5.0, 5.0, 1.0, std::nan(""), 3.0, 2.0};
  const BinnedSeries binned = log_bin(t, v, 1);
  ASSERT_EQ(binned.t.size(), 2u);
  EXPECT_DOUBLE_EQ(binned.value[0], 1.0);
  EXPECT_DOUBLE_EQ(binned.value[1], 2.0);
}

}  // namespace
}  // namespace pressrig::analysis
