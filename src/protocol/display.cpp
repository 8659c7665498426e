#include "protocol/display.hpp"

#include <cmath>
#include <cstdio>

namespace pressrig::protocol {

std::string show_number(double value) {
  if (std::isnan(value)) return "?";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", value);
  return buffer;
}

std::string show_position(double metres) {
  return show_number(metres * 1e3) + " mm";
}
std::string show_speed(double metres_per_second) {
  return show_number(metres_per_second * 6e4) + " mm/min";
}

std::string show_load(double newtons) {
  if (std::abs(newtons) >= 1e3) return show_number(newtons / 1e3) + " kN";
  return show_number(newtons) + " N";
}

std::string show_load_rate(double newtons_per_second) {
  return show_number(newtons_per_second) + " N/s";
}

std::string show_stress(double pascals) {
  if (std::abs(pascals) < 1e5 && pascals != 0.0) return show_number(pascals / 1e3) + " kPa";
  return show_number(pascals / 1e6) + " MPa";
}

std::string show_stress_rate(double pascals_per_second) {
  return show_number(pascals_per_second / 1e6) + " MPa/s";
}

std::string show_strain(double strain) {
  return show_number(strain);
}
std::string show_strain_rate(double per_second) {
  return show_number(per_second) + " 1/s";
}
std::string show_frequency(double hertz) {
  return show_number(hertz) + " Hz";
}

std::string show_duration(double seconds) {
  if (!std::isfinite(seconds)) return "unknown";
  char buffer[48];
  if (seconds < 9.995) {
    // short stages (a fast step lasts 0.18 s) would all read 0:00:00; from 9.995 s on, "%.2f" gives 10.00
    std::snprintf(buffer, sizeof buffer, "0:00:0%.2f", seconds);
    return buffer;
  }
  if (seconds >= 3.6e15) {  // a million million hours: beyond what llround and the h:mm:ss columns hold
    std::snprintf(buffer, sizeof buffer, "%.3g h", seconds / 3600.0);
    return buffer;
  }
  const auto total = static_cast<long long>(std::llround(seconds));
  std::snprintf(buffer, sizeof buffer, "%lld:%02lld:%02lld", total / 3600, (total / 60) % 60, total % 60);
  return buffer;
}

std::string show_setpoint(StageControl control, double value, double area) {
  switch (control) {
    case StageControl::position: return show_position(value);
    case StageControl::load: return show_load(value);
    case StageControl::stress: return show_stress(value / area) + " (" + show_load(value) + ")";
    case StageControl::strain: return show_strain(value);
  }
  return show_number(value);
}

std::string show_rate(StageControl control, double rate, double area) {
  switch (control) {
    case StageControl::position: return show_speed(rate);
    case StageControl::load: return show_load_rate(rate);
    case StageControl::stress: return show_stress_rate(rate / area);
    case StageControl::strain: return show_strain_rate(rate);
  }
  return show_number(rate);
}

}  // namespace pressrig::protocol
