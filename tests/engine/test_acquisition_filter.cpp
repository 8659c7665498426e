#include <gtest/gtest.h>

#include <cmath>

#include "engine/acquisition_filter.hpp"

namespace pressrig::engine {
namespace {

TEST(AcquisitionFilter, UniformKeepsEverySample) {
  AcquisitionFilter filter;
  filter.begin_stage(protocol::Acquisition{}, 3.0);
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(filter.keep(3.0 + 0.01 * i));
}

TEST(AcquisitionFilter, LogSpacedKeepsOnePerInstantOnADenseStream) {
  protocol::Acquisition log;
  log.log_spaced = true;
  log.log_first = 1e-3;
  log.log_per_decade = 5;
  AcquisitionFilter filter;
  filter.begin_stage(log, 10.0);
  std::vector<double> kept;
  for (int i = 0; i <= 1050000; ++i) {
    const double t = 10.0 + 1e-5 * i;  // 10.5 s of stream at 100 kHz
    if (filter.keep(t)) kept.push_back(t - 10.0);
  }
  // The stage start, then 1 ms .. 10 s: 4 decades at 5 per decade = 21 instants.
  ASSERT_EQ(kept.size(), 22u);
  EXPECT_DOUBLE_EQ(kept[0], 0.0);
  for (std::size_t i = 2; i < kept.size(); ++i)
    EXPECT_NEAR(std::log10(kept[i] / kept[i - 1]), 0.2, 0.01) << "at " << i;
}

TEST(AcquisitionFilter, NewStageRestartsTheLogClock) {
  protocol::Acquisition log;
  log.log_spaced = true;
  log.log_first = 0.1;
  log.log_per_decade = 1;
  AcquisitionFilter filter;
  filter.begin_stage(log, 0.0);
  EXPECT_TRUE(filter.keep(0.0));
  EXPECT_FALSE(filter.keep(0.05));
  EXPECT_TRUE(filter.keep(0.1));
  filter.begin_stage(log, 5.0);
  EXPECT_TRUE(filter.keep(5.0));
  EXPECT_TRUE(filter.keep(5.1));
  EXPECT_FALSE(filter.keep(5.5));
}

}  // namespace
}  // namespace pressrig::engine
