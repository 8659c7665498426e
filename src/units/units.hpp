// Physical quantities written as text ("0.1 mm/min", "0.5 MPa", "9.8e-3 1/s") parsed to SI values.
//
// Stateless free functions, safe to call from any thread. Used at configuration time only (protocol loading),
// so errors are exceptions: UnitError names the text and what is wrong with it.
//
// Grammar: NUMBER [UNITS], UNITS = ("1" | TERM {("*"|".") TERM}) ["/" TERM {("*"|".") TERM}],
// TERM = [PREFIX] SYMBOL [["^"] ["-"] DIGITS]. Symbols: m g s N Pa Hz (prefixes n u µ m c k M G), min, h,
// rad (an angle: "10 rad/s" is an angular velocity, not a frequency).
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace pressrig::units {

// Integer exponents of the SI base units the press needs: metre, kilogram, second; and of the radian, kept
// apart (SI counts it as 1) so that an angular frequency in rad/s is not taken for a cycle frequency in Hz,
// which is 2 pi times fewer.
struct Dimension {
  int m = 0;
  int kg = 0;
  int s = 0;
  int rad = 0;
  friend bool operator==(const Dimension&, const Dimension&) = default;
};

Dimension operator*(Dimension, Dimension);
Dimension operator/(Dimension, Dimension);

namespace dims {
inline constexpr Dimension dimensionless{0, 0, 0};
inline constexpr Dimension length{1, 0, 0};
inline constexpr Dimension mass{0, 1, 0};
inline constexpr Dimension time{0, 0, 1};
inline constexpr Dimension area{2, 0, 0};
inline constexpr Dimension velocity{1, 0, -1};
inline constexpr Dimension frequency{0, 0, -1};  // also a strain rate
inline constexpr Dimension force{1, 1, -2};
inline constexpr Dimension force_rate{1, 1, -3};
inline constexpr Dimension stress{-1, 1, -2};
inline constexpr Dimension stress_rate{-1, 1, -3};
inline constexpr Dimension density{-3, 1, 0};
inline constexpr Dimension angle{0, 0, 0, 1};
inline constexpr Dimension angular_velocity{0, 0, -1, 1};
}  // namespace dims

struct Quantity {
  double value = 0.0;  // in SI units of `dimension`
  Dimension dimension;
};

class UnitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  // `text` quoted (cut to 60 bytes at a character's boundary) before `reason`; reason() alone, for a caller
  // whose own message already shows the text.
  UnitError(std::string_view text, std::string reason);
  const std::string& reason() const { return reason_; }

 private:
  std::string reason_;
};

// Parses "<number> [unit]"; throws UnitError for empty text, a missing or non-finite number, an unknown unit
// or trailing garbage.
Quantity parse_quantity(std::string_view text);

// Parses and checks the dimension; throws UnitError("expected a stress (Pa), got a length (m) ...").
double parse_as(std::string_view text, Dimension expected);

// The SI unit of a dimension written out: "Pa", "m/s", "1/s", "kg/m^3", "m^-1*kg*s^-2" when it has no name.
std::string si_unit(Dimension);
// "a stress (Pa)", "a length (m)", "a dimensionless number (1)", ...
std::string describe(Dimension);

}  // namespace pressrig::units
