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

protocol::Limits speed_limit(double max_rate) {
  protocol::Limits limits;
  limits.max_load = 300e3;
  limits.max_stroke = 0.1;
  limits.max_rate = max_rate;
  return limits;
}

// Streams `seconds` of 1 kHz samples whose position follows `position(t)` plus 0.5 um rms of sensor noise,
// and returns the first trip with its frame time.
std::optional<std::pair<double, LimitTrip>> stream(LimitSupervisor& supervisor,
                                                   const std::function<double(double)>& position,
                                                   double seconds) {
  std::mt19937_64 random(7);
  std::normal_distribution<double> noise(0.0, 0.5e-6);
  for (std::uint64_t i = 0; i <= static_cast<std::uint64_t>(seconds * 1000.0); ++i) {
    frame::Sample sample;
    sample.sequence = i;
    sample.time = 1e-3 * static_cast<double>(i);
    sample.position = position(sample.time) + noise(random);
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

TEST(LimitSupervisorSpeed, TakingUpTheFramesDeflectionBelowTwiceTheLimitDoesNotTrip) {
  LimitSupervisor supervisor(speed_limit(60 * mm_per_min));
  const auto trip = stream(
      supervisor, [](double t) { return 1.9 * 60 * mm_per_min * t; }, 5.0);
  EXPECT_FALSE(trip) << trip->second.what;
}

TEST(LimitSupervisorSpeed, ARunawayTripsWithinTwoSpansAndSaysHowFast) {
  LimitSupervisor supervisor(speed_limit(1 * mm_per_min));
  // Still for 1 s, then the crosshead runs at 600 mm/min: a specimen giving way in load control.
  const auto trip = stream(
      supervisor, [](double t) { return t < 1.0 ? 0.0 : 600 * mm_per_min * (t - 1.0); }, 5.0);
  ASSERT_TRUE(trip);
  EXPECT_GT(trip->first, 1.0);
  EXPECT_LE(trip->first, 1.0 + 2 * LimitSupervisor::speed_span + 1e-9);
  EXPECT_NE(trip->second.what.find("crosshead speed"), std::string::npos) << trip->second.what;
  EXPECT_NE(trip->second.what.find("the limit max rate 1 mm/min"), std::string::npos) << trip->second.what;
}

TEST(LimitSupervisorSpeed, NoRateLimitNoSpeedTrip) {
  LimitSupervisor supervisor(speed_limit(0.0));
  const auto trip = stream(
      supervisor, [](double t) { return 600 * mm_per_min * t; }, 2.0);
  EXPECT_FALSE(trip) << trip->second.what;
}

}  // namespace
}  // namespace pressrig::engine
