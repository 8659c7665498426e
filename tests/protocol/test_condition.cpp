#include <gtest/gtest.h>

#include <string>

#include "protocol/condition.hpp"

namespace {

using namespace pressrig::protocol;
using pressrig::frame::Channel;
using pressrig::frame::Comparison;

TEST(Condition, ParsesStressAndConvertsToLoad) {
  const auto written = parse_condition("stress >= 0.5 MPa");
  EXPECT_EQ(written.channel, ConditionChannel::stress);
  EXPECT_EQ(written.comparison, Comparison::greater_equal);
  EXPECT_DOUBLE_EQ(written.threshold, 0.5e6);
  const auto frame = to_frame_condition(written, 2e-3);
  EXPECT_EQ(frame.channel, Channel::load);
  EXPECT_DOUBLE_EQ(frame.threshold, 1000.0);
}

TEST(Condition, ParsesEachChannel) {
  EXPECT_EQ(to_frame_condition(parse_condition("load <= 5 N"), 1.0).channel, Channel::load);
  EXPECT_EQ(parse_condition("load <= 5 N").comparison, Comparison::less_equal);
  EXPECT_DOUBLE_EQ(to_frame_condition(parse_condition("position>=2 mm"), 1.0).threshold, 2e-3);
  EXPECT_EQ(to_frame_condition(parse_condition("strain >= 1.5e-3"), 1.0).channel, Channel::strain);
}

void expect_rejected(const char* text, const char* fragment) {
  try {
    parse_condition(text);
    ADD_FAILURE() << "accepted " << text;
  } catch (const ConditionError& error) {
    EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos) << error.what();
  }
}

TEST(Condition, RejectsMalformedText) {
  expect_rejected("stress 0.5 MPa", "expected \"CHANNEL >= VALUE\"");
  expect_rejected("force >= 5 N", "unknown channel \"force\"");
  expect_rejected("load > 5 N", "expected the comparison >= or <=");
  expect_rejected("load == 5 N", "expected the comparison");
  expect_rejected("load >= 5 mm", "expected a force (N), got a length (m)");
  expect_rejected("strain >= 1 1/s", "expected a dimensionless number");
  expect_rejected("load >=", "empty quantity");
}

}  // namespace
