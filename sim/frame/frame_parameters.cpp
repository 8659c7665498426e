#include "sim/frame/frame_parameters.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace pressrig::sim {
namespace {

void require(bool condition, const char* field, double value, const char* what) {
  if (condition) return;
  std::ostringstream message;
  message << "SimulatedFrame: " << field << " = " << value << " must be " << what;
  throw std::invalid_argument(message.str());
}

bool positive(double value) { return value > 0.0 && std::isfinite(value); }
bool non_negative(double value) { return value >= 0.0 && std::isfinite(value); }

}  // namespace

void FrameParameters::validate() const {
  require(positive(servo_rate), "servo_rate", servo_rate, "finite and > 0 (Hz)");
  require(positive(max_speed), "max_speed", max_speed, "finite and > 0 (m/s)");
  require(positive(max_acceleration), "max_acceleration", max_acceleration, "finite and > 0 (m/s^2)");
  require(positive(frame_stiffness), "frame_stiffness", frame_stiffness, "finite and > 0 (N/m)");
  require(positive(load_capacity), "load_capacity", load_capacity, "finite and > 0 (N)");
  require(positive(stroke), "stroke", stroke, "finite and > 0 (m)");
  require(non_negative(initial_gap) && initial_gap < 0.5 * stroke, "initial_gap", initial_gap,
          ">= 0 and inside the upper half stroke (m)");
  require(non_negative(load_noise), "load_noise", load_noise, ">= 0 (N)");
  require(non_negative(load_resolution), "load_resolution", load_resolution, ">= 0 (N)");
  require(non_negative(position_noise), "position_noise", position_noise, ">= 0 (m)");
  require(non_negative(position_resolution), "position_resolution", position_resolution, ">= 0 (m)");
  require(non_negative(strain_noise), "strain_noise", strain_noise, ">= 0");
  require(non_negative(strain_resolution), "strain_resolution", strain_resolution, ">= 0");
  // The discrete loop moves the error by 2 pi f / servo_rate per tick; beyond ~0.3 it rings.
  require(positive(control_bandwidth) && control_bandwidth * 20.0 <= servo_rate, "control_bandwidth",
          control_bandwidth, "> 0 and <= servo_rate / 20 (Hz)");
  require(non_negative(integral_bandwidth) && integral_bandwidth * 4.0 <= control_bandwidth, "integral_bandwidth",
          integral_bandwidth, ">= 0 and <= control_bandwidth / 4 (Hz)");
  require(positive(min_stiffness), "min_stiffness", min_stiffness, "finite and > 0 (N/m)");
  require(positive(unload_rate), "unload_rate", unload_rate, "finite and > 0 (N/s)");
  require(positive(contact_approach_speed), "contact_approach_speed", contact_approach_speed,
          "finite and > 0 (m/s)");
}

}  // namespace pressrig::sim
