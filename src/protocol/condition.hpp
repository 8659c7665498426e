// End conditions written as text: "stress >= 0.5 MPa", "load <= 5 N", "position >= 2 mm", "strain >= 1e-3".
//
// Pure functions used by the compiler on the loading thread; errors are ConditionError with what is wrong.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

#include "drivers/frame_types.hpp"

namespace pressrig::protocol {

// The channels a protocol may name; stress is the host's view of load over the sample area.
enum class ConditionChannel { position, load, stress, strain };

struct WrittenCondition {
  ConditionChannel channel = ConditionChannel::load;
  frame::Comparison comparison = frame::Comparison::greater_equal;
  double threshold = 0.0;  // SI unit of `channel` (Pa for stress)
};

class ConditionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

WrittenCondition parse_condition(std::string_view text);

// The frame's form: stress becomes load with `area` (m^2).
frame::ChannelCondition to_frame_condition(const WrittenCondition&, double area);

}  // namespace pressrig::protocol
