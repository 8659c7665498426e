#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "engine/acquisition_filter.hpp"

namespace pressrig::engine {
namespace {

TEST(AcquisitionFilter, UniformKeepsEverySample) {
  AcquisitionFilter filter;
  filter.begin_stage(protocol::Acquisition{}, 3.0);
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(filter.keep(3.0 + 0.01 * i));
}

TEST(AcquisitionFilter, UniformSlowerThanTheStreamKeepsOneSamplePerPeriod) {
  protocol::Acquisition slow;
  slow.rate = 0.05;  // one sample every 20 s, streamed at slow_stream_rate
  AcquisitionFilter filter;
  filter.begin_stage(slow, 3.0);
  std::vector<double> kept;
  for (int i = 0; i <= 1000; ++i) {
    // A stream at 10 Hz whose timestamps wobble by up to +-10 ms around the ticks.
    const double t = 3.0 + 0.1 * i + 0.01 * std::sin(1.7 * i);
    if (filter.keep(t)) kept.push_back(t - 3.0);
  }
  ASSERT_EQ(kept.size(), 6u);  // the stage start, then 20, 40, 60, 80 and 100 s
  for (std::size_t k = 0; k < kept.size(); ++k) EXPECT_NEAR(kept[k], 20.0 * k, 0.011) << "at " << k;
}

TEST(AcquisitionFilter, ThinningKeepsOneSamplePerInstantWhenInstantsFallBetweenTicks) {
  // 0.3 Hz on a 10 Hz stream: the instants 3.333.., 6.666.., 10 s fall a third of a tick from one tick, and
  // 0.4 Hz puts every odd instant (2.5, 7.5 s) exactly halfway between two
  for (const double rate : {0.3, 0.4, 0.8}) {
    protocol::Acquisition slow;
    slow.rate = rate;
    AcquisitionFilter filter;
    filter.begin_stage(slow, 0.0);
    std::vector<double> kept;
    for (int i = 0; i <= 1000; ++i)
      if (filter.keep(0.1 * i)) kept.push_back(0.1 * i);
    ASSERT_EQ(kept.size(), static_cast<std::size_t>(std::floor(100.0 * rate + 1e-9)) + 1) << rate << " Hz";
    for (std::size_t k = 1; k < kept.size(); ++k)
      EXPECT_NEAR(kept[k], static_cast<double>(k) / rate, 0.05 + 1e-9) << rate << " Hz, instant " << k;
  }
}

TEST(AcquisitionFilter, AStageStreamedAtItsOwnRateKeepsEverySample) {
  for (const double rate : {protocol::slow_stream_rate, 250.0}) {
    protocol::Acquisition exact;
    exact.rate = rate;
    EXPECT_EQ(exact.stream_rate(), exact.rate);
    AcquisitionFilter filter;
    filter.begin_stage(exact, 0.0);
    for (int i = 0; i < 100; ++i)
      EXPECT_TRUE(filter.keep((i + 0.3 * std::sin(2.3 * i)) / rate)) << rate << " Hz, at " << i;
  }
}

// Below 10 Hz the software limits and the link watchdog hear from the press ten times a second at least: the
// frame streams at the smallest multiple of the rate with a whole-millisecond period, so the kept instants
// are stream ticks (until 2026-12-25 a 1 Hz stage streamed at 1 Hz, and its limits were checked once a
// second).
TEST(AcquisitionFilter, BelowTenHertzTheStreamIsAWholeMillisecondMultipleOfTheRate) {
  const std::vector<std::pair<double, double>> streams = {{1.0, 10.0},
                                                          {2.0, 10.0},
                                                          {4.0, 20.0},
                                                          {5.0, 10.0},
                                                          {8.0, 40.0},
                                                          {6.25, 12.5},
                                                          {0.05, 10.0},
                                                          {1.0 / 60.0, 10.0},
                                                          {0.3, 10.0},
                                                          {3.0, 10.0},
                                                          {1000.0 / 127.0, 10.0},
                                                          {10.0, 10.0},
                                                          {250.0, 250.0}};
  for (const auto& [rate, expected] : streams) {
    protocol::Acquisition acquisition;
    acquisition.rate = rate;
    EXPECT_DOUBLE_EQ(acquisition.stream_rate(), expected) << rate << " Hz";
  }

  protocol::Acquisition four_hertz;
  four_hertz.rate = 4.0;
  AcquisitionFilter filter;
  filter.begin_stage(four_hertz, 2.0);
  std::vector<double> kept;
  for (int tick = 0; tick <= 200; ++tick)  // 10 s of a 20 Hz stream
    if (filter.keep(2.0 + tick / 20.0)) kept.push_back(tick / 20.0);
  ASSERT_EQ(kept.size(), 41u);
  for (std::size_t k = 0; k < kept.size(); ++k) EXPECT_DOUBLE_EQ(kept[k], k / 4.0) << "instant " << k;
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
