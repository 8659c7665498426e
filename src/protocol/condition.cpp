#include "protocol/condition.hpp"

#include "protocol/json_text.hpp"
#include "units/units.hpp"

namespace pressrig::protocol {
namespace {

struct ChannelInfo {
  std::string_view name;
  ConditionChannel channel;
  units::Dimension dimension;
};

constexpr ChannelInfo channels[] = {
    {"position", ConditionChannel::position, units::dims::length},
    {"load", ConditionChannel::load, units::dims::force},
    {"stress", ConditionChannel::stress, units::dims::stress},
    {"strain", ConditionChannel::strain, units::dims::dimensionless},
};

std::string_view trim(std::string_view text) {
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  return text;
}

}  // namespace

WrittenCondition parse_condition(std::string_view text) {
  const auto operator_at = text.find_first_of("<>=!");
  if (operator_at == std::string_view::npos) {
    throw ConditionError("expected \"CHANNEL >= VALUE\" or \"CHANNEL <= VALUE\", got " + quoted_text(text));
  }
  const auto channel_name = trim(text.substr(0, operator_at));
  const ChannelInfo* channel = nullptr;
  for (const auto& candidate : channels) {
    if (candidate.name == channel_name) channel = &candidate;
  }
  if (!channel) {
    throw ConditionError("unknown channel " + quoted_text(channel_name) +
                         " (expected position, load, stress or strain)");
  }
  const auto operator_text = text.substr(operator_at, 2);
  WrittenCondition condition;
  condition.channel = channel->channel;
  if (operator_text == ">=") {
    condition.comparison = frame::Comparison::greater_equal;
  } else if (operator_text == "<=") {
    condition.comparison = frame::Comparison::less_equal;
  } else {
    throw ConditionError("expected the comparison >= or <= in " + quoted_text(text));
  }
  const auto value_text = trim(text.substr(operator_at + 2));
  try {
    condition.threshold = units::parse_as(value_text, channel->dimension);
  } catch (const units::UnitError& problem) {
    // (the unit parser quotes the value as written, cut but not escaped)
    throw ConditionError("threshold for " + std::string(channel->name) + ": " + displayable(problem.what()));
  }
  return condition;
}

frame::ChannelCondition to_frame_condition(const WrittenCondition& written, double area) {
  frame::ChannelCondition condition;
  condition.comparison = written.comparison;
  condition.threshold = written.threshold;
  switch (written.channel) {
    case ConditionChannel::position: condition.channel = frame::Channel::position; break;
    case ConditionChannel::load: condition.channel = frame::Channel::load; break;
    case ConditionChannel::strain: condition.channel = frame::Channel::strain; break;
    case ConditionChannel::stress:
      condition.channel = frame::Channel::load;
      condition.threshold = written.threshold * area;
      break;
  }
  return condition;
}

}  // namespace pressrig::protocol
