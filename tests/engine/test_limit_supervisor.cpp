// The host's software limits, sample by sample; here the crosshead speed, which no load-time check can bound
// in load, stress or strain control.
#include <gtest/gtest.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <random>

#include "engine/limit_supervisor.hpp"

namespace pressrig::engine {
namespace {

constexpr double mm_per_min = 1e-3 / 60.0;  // m/s

protocol::Limits speed_limit(double max_speed) {
  protocol::Limits limits;
  limits.max_load = 300e3;
  limits.max_stroke = 0.1;
  limits.max_rate = max_speed;
  limits.max_speed = max_speed;
  return limits;
}

// Streams `seconds` of samples at `rate`, from frame time 1000 s, whose position follows `position(t)` (t
// from the stream's start) plus 0.5 um rms of sensor noise, and returns the first trip with its frame time.
std::optional<std::pair<double, LimitTrip>> stream(LimitSupervisor& supervisor,
                                                   const std::function<double(double)>& position,
                                                   double seconds, double rate = 1000.0) {
  std::mt19937_64 random(7);
  std::normal_distribution<double> noise(0.0, 0.5e-6);
  for (std::uint64_t i = 0; i <= static_cast<std::uint64_t>(seconds * rate); ++i) {
    frame::Sample sample;
    sample.sequence = i;
    const double since_start = static_cast<double>(i) / rate;
    sample.time = 1000.0 + since_start;  // late in a run, where spans add up with rounding
    sample.position = position(since_start) + noise(random);
    if (auto trip = supervisor.check(sample)) return std::make_pair(sample.time, *trip);
  }
  return std::nullopt;
}

TEST(LimitSupervisorSpeed, ARampAtTheLimitWithSensorNoiseDoesNotTrip) {
  LimitSupervisor supervisor(speed_limit(0.1 * mm_per_min));
  const auto trip = stream(
      supervisor, [](double t) { return 0.1 * mm_per_min * t; }, 30.0);
  EXPECT_FALSE(trip) << trip->second.what;
}

TEST(LimitSupervisorSpeed, AtTheLimitAt20HzDoesNotTripAndAboveItsMarginDoes) {
  LimitSupervisor at_the_limit(speed_limit(60 * mm_per_min));
  const auto none = stream(
      at_the_limit, [](double t) { return 60 * mm_per_min * t; }, 30.0, 20.0);
  EXPECT_FALSE(none) << none->second.what;
  LimitSupervisor above(speed_limit(60 * mm_per_min));
  const auto trip = stream(
      above, [](double t) { return 1.2 * 60 * mm_per_min * t; }, 30.0, 20.0);
  ASSERT_TRUE(trip);
  EXPECT_NE(trip->second.what.find("over 0.1 s"), std::string::npos)
      << trip->second.what;  // two 0.05 s steps
}

TEST(LimitSupervisorSpeed, ARunawayTripsWithinTwoSpansAndSaysHowFast) {
  LimitSupervisor supervisor(speed_limit(1 * mm_per_min));
  // Still for 1 s, then the crosshead runs at 600 mm/min: a specimen giving way in load control.
  const auto trip = stream(
      supervisor, [](double t) { return t < 1.0 ? 0.0 : 600 * mm_per_min * (t - 1.0); }, 5.0);
  ASSERT_TRUE(trip);
  EXPECT_GT(trip->first, 1001.0);
  EXPECT_LE(trip->first, 1001.0 + 2 * LimitSupervisor::speed_span + 1e-9);
  EXPECT_NE(trip->second.what.find("crosshead speed"), std::string::npos) << trip->second.what;
  EXPECT_NE(trip->second.what.find("the limit max speed 1 mm/min"), std::string::npos) << trip->second.what;
}

TEST(LimitSupervisorSpeed, WithoutMaxSpeedTheSpeedIsNotSupervised) {
  protocol::Limits limits = speed_limit(1 * mm_per_min);
  limits.max_speed = 0.0;  // max_rate alone bounds what stages command, not what the crosshead does
  LimitSupervisor supervisor(limits);
  const auto trip = stream(
      supervisor, [](double t) { return 600 * mm_per_min * t; }, 2.0);
  EXPECT_FALSE(trip) << trip->second.what;
}

// The stroke is bounded both ways (a retraction past the start as much as a compression) and the trip says
// where the crosshead was, in mm; until 2026-12-25 no test tripped it.
TEST(LimitSupervisorStroke, APositionPastTheStrokeEitherWayTripsAndSaysWhere) {
  for (const double direction : {1.0, -1.0}) {
    LimitSupervisor supervisor(speed_limit(0.0));  // max_stroke 0.1 m, no speed supervision
    const auto trip = stream(
        supervisor, [&](double t) { return direction * 0.02 * t; }, 10.0, 100.0);
    ASSERT_TRUE(trip) << direction;
    EXPECT_NEAR(trip->first - 1000.0, 5.0, 0.011) << direction;
    EXPECT_NE(trip->second.what.find("position " + std::string(direction < 0 ? "-" : "") + "100"),
              std::string::npos)
        << trip->second.what;
    EXPECT_NE(trip->second.what.find("exceeds the limit 100 mm"), std::string::npos) << trip->second.what;
  }
}

}  // namespace
}  // namespace pressrig::engine
