// Human-readable quantities for summaries and messages: SI values shown in the units lab operators use
// ("0.1 mm/min", "8.107 kN", "4 MPa", "1:00:00"). Pure functions, any thread.
#pragma once

#include <string>

#include "protocol/stage_plan.hpp"

namespace pressrig::protocol {

std::string show_number(double value);             // 4 significant digits
std::string show_position(double metres);          // mm
std::string show_speed(double metres_per_second);  // mm/min
std::string show_load(double newtons);             // N or kN
std::string show_load_rate(double newtons_per_second);
std::string show_stress(double pascals);           // MPa or kPa
std::string show_stress_rate(double pascals_per_second);
std::string show_strain(double strain);
std::string show_strain_rate(double per_second);   // 1/s
std::string show_frequency(double hertz);
std::string show_duration(double seconds);         // h:mm:ss, "unknown" for NaN

// A setpoint or rate of a stage in its control's display unit; stress values are load / area.
std::string show_setpoint(StageControl control, double segment_value, double area);
std::string show_rate(StageControl control, double segment_rate, double area);

}  // namespace pressrig::protocol
