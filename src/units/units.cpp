#include "units/units.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

namespace pressrig::units {

Dimension operator*(Dimension a, Dimension b) {
  return {a.m + b.m, a.kg + b.kg, a.s + b.s, a.rad + b.rad};
}
Dimension operator/(Dimension a, Dimension b) {
  return {a.m - b.m, a.kg - b.kg, a.s - b.s, a.rad - b.rad};
}

namespace {

struct UnitSymbol {
  std::string_view symbol;
  double factor;  // SI value of one unit
  Dimension dimension;
  bool takes_prefix;
};

// rad, an angle of its own (see Dimension): docs/dem.md gives angular velocities in rad/s, which had been
// refused as "unknown unit". No prefixes, so it cannot shadow a prefixed symbol.
constexpr std::array<UnitSymbol, 9> unit_symbols{{
    {"m", 1.0, dims::length, true},
    {"g", 1e-3, dims::mass, true},
    {"s", 1.0, dims::time, true},
    {"N", 1.0, dims::force, true},
    {"Pa", 1.0, dims::stress, true},
    {"Hz", 1.0, dims::frequency, true},
    {"min", 60.0, dims::time, false},
    {"h", 3600.0, dims::time, false},
    {"rad", 1.0, dims::angle, false},
}};

struct Prefix {
  std::string_view text;
  double factor;
};

constexpr std::array<Prefix, 10> prefixes{{
    {"n", 1e-9},
    {"u", 1e-6},
    {"\xC2\xB5", 1e-6},  // micro sign
    {"\xCE\xBC", 1e-6},  // greek small mu
    {"m", 1e-3},
    {"c", 1e-2},
    {"k", 1e3},
    {"M", 1e6},
    {"G", 1e9},
    {"", 1.0},
}};

struct Term {
  double factor = 1.0;
  Dimension dimension;
};

// A quoted value or unit is cut to 60 bytes, back to a character's first byte so that the message stays
// UTF-8: a message names what is wrong, it does not repeat a 100 kB field. (protocol::shortened does the
// same above this library.)
std::string clipped(std::string_view text) {
  if (text.size() <= 60) return std::string(text);
  std::size_t cut = 57;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  return std::string(text.substr(0, cut)) + "...";
}

// The character that starts `text`, for "unexpected ... in the unit": a byte alone of a UTF-8 sequence made
// the message invalid UTF-8 (which the JSON report could not hold), and a no-break space or a control shown
// as itself looks like nothing at all, so anything but printable ASCII is named by its code point too.
std::string character_at(std::string_view text) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  char name[32];
  if (byte(0) >= 0x20 && byte(0) < 0x7F) return std::string{'\'', text[0], '\''};
  if (byte(0) < 0x80) {
    std::snprintf(name, sizeof name, "U+%04X", byte(0));
    return name;
  }
  const std::size_t length = byte(0) >= 0xF0 ? 4 : byte(0) >= 0xE0 ? 3 : byte(0) >= 0xC0 ? 2 : 0;
  bool valid = length > 0 && byte(0) <= 0xF4 && text.size() >= length;
  unsigned code = valid ? byte(0) & (0x7F >> length) : 0;
  for (std::size_t i = 1; valid && i < length; ++i) {
    valid = (byte(i) & 0xC0) == 0x80;
    code = (code << 6) | (byte(i) & 0x3F);
  }
  static constexpr unsigned smallest[] = {0, 0, 0x80, 0x800, 0x10000};
  if (!valid || code < smallest[length] || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) {
    std::snprintf(name, sizeof name, "byte 0x%02X", byte(0));
    return name;
  }
  if (code < 0xA0) {  // a C1 control
    std::snprintf(name, sizeof name, "U+%04X", code);
    return name;
  }
  std::snprintf(name, sizeof name, " (U+%04X)", code);
  std::string shown(1, '\'');  // appended piece by piece: GCC 12 warns falsely (-Wrestrict) on a + chain here
  shown.append(text.substr(0, length));
  shown += '\'';
  shown += name;
  return shown;
}

[[noreturn]] void fail(std::string_view text, const std::string& what) {
  throw UnitError(text, what);
}

Dimension power(Dimension d, int exponent) {
  return {d.m * exponent, d.kg * exponent, d.s * exponent, d.rad * exponent};
}

std::optional<Term> lookup_symbol(std::string_view word) {
  for (const auto& unit : unit_symbols) {
    if (unit.symbol == word) return Term{unit.factor, unit.dimension};
  }
  for (const auto& prefix : prefixes) {
    if (prefix.text.empty() || !word.starts_with(prefix.text)) continue;
    const auto rest = word.substr(prefix.text.size());
    for (const auto& unit : unit_symbols) {
      if (unit.takes_prefix && unit.symbol == rest) return Term{prefix.factor * unit.factor, unit.dimension};
    }
  }
  return std::nullopt;
}

bool is_letter(char c) {
  const auto byte = static_cast<unsigned char>(c);
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || byte >= 0x80;  // UTF-8 bytes for µ/μ
}

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

// Parses the unit expression after the number; `whole` is the original text for messages.
class UnitExpressionParser {
 public:
  UnitExpressionParser(std::string_view units, std::string_view whole) : units_(units), whole_(whole) {}

  Term parse() {
    Term result;
    if (units_.starts_with("1") && units_.size() > 1 && units_[1] == '/') {
      pos_ = 1;  // "1/s"
    } else {
      result = parse_product();
    }
    if (pos_ < units_.size() && units_[pos_] == '/') {
      ++pos_;
      const Term denominator = parse_product();
      result.factor /= denominator.factor;
      result.dimension = result.dimension / denominator.dimension;
    }
    if (pos_ < units_.size()) {
      if (units_[pos_] == '/') fail(whole_, "more than one '/' in the unit");
      fail(whole_,
           "unexpected " + character_at(units_.substr(pos_)) + " in the unit \"" + clipped(units_) + "\"");
    }
    return result;
  }

 private:
  Term parse_product() {
    Term product = parse_term();
    while (pos_ < units_.size() && (units_[pos_] == '*' || units_[pos_] == '.')) {
      ++pos_;
      const Term next = parse_term();
      product.factor *= next.factor;
      product.dimension = product.dimension * next.dimension;
    }
    return product;
  }

  Term parse_term() {
    const std::size_t start = pos_;
    while (pos_ < units_.size() && is_letter(units_[pos_])) ++pos_;
    const auto word = units_.substr(start, pos_ - start);
    if (word.empty()) fail(whole_, "expected a unit symbol at \"" + clipped(units_.substr(start)) + "\"");
    auto term = lookup_symbol(word);
    if (!term) fail(whole_, "unknown unit \"" + clipped(word) + "\"");
    const int exponent = parse_exponent();
    term->factor = std::pow(term->factor, exponent);
    term->dimension = power(term->dimension, exponent);
    return *term;
  }

  int parse_exponent() {
    const bool caret = pos_ < units_.size() && units_[pos_] == '^';
    if (caret) ++pos_;
    const bool negative = pos_ < units_.size() && units_[pos_] == '-';
    if (negative) ++pos_;
    const std::size_t start = pos_;
    while (pos_ < units_.size() && is_digit(units_[pos_])) ++pos_;
    if (pos_ == start) {
      if (caret || negative) fail(whole_, "missing exponent digits after '^'");
      return 1;
    }
    int exponent = 0;
    std::from_chars(units_.data() + start, units_.data() + pos_, exponent);
    if (exponent == 0 || exponent > 9) fail(whole_, "unit exponent must be 1 to 9");
    return negative ? -exponent : exponent;
  }

  std::string_view units_;
  std::string_view whole_;
  std::size_t pos_ = 0;
};

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

}  // namespace

Quantity parse_quantity(std::string_view text) {
  const auto trimmed = trim(text);
  if (trimmed.empty()) fail(text, "empty quantity");
  std::string_view number_text = trimmed;
  if (number_text.front() == '+') number_text.remove_prefix(1);
  if (number_text.empty() ||
      !(is_digit(number_text.front()) || number_text.front() == '.' || number_text.front() == '-')) {
    fail(text, "expected a number first");
  }
  double value = 0.0;
  const auto [end, error] =
      std::from_chars(number_text.data(), number_text.data() + number_text.size(), value);
  if (error == std::errc::result_out_of_range) {
    // from_chars refuses both 1e400 and 1e-400 (and 0.000...1 with 400 zeros); strtod tells them apart
    const std::string matched(number_text.data(), end);
    const bool tiny = std::abs(std::strtod(matched.c_str(), nullptr)) < 1.0;
    fail(text, tiny ? "the number is too small for a double (below about 5e-324)"
                    : "the number is beyond the range of a double (about 1.8e308)");
  }
  if (error != std::errc{}) fail(text, "expected a number first");
  if (!std::isfinite(value)) fail(text, "the number must be finite");
  auto units = std::string_view(end, static_cast<std::size_t>(number_text.data() + number_text.size() - end));
  const bool separated = !units.empty() && (units.front() == ' ' || units.front() == '\t');
  units = trim(units);
  if (units.empty()) return {value, dims::dimensionless};
  if (!separated && !is_letter(units.front())) {
    fail(text, "unexpected " + character_at(units) + " after the number");
  }
  const Term term = UnitExpressionParser(units, text).parse();
  // "1e308 km" is finite as written but not in SI; an infinite limit or duration would pass for "none"
  if (!std::isfinite(value * term.factor))
    fail(text, "the value is beyond the range of a double in SI units");
  return {value * term.factor, term.dimension};
}

namespace {
std::string quoted_with(std::string_view text, const std::string& reason) {
  std::string message(1, '"');  // built step by step: GCC 12 warns falsely on "\"" + string&&
  message += clipped(text);
  message += "\": ";
  message += reason;
  return message;
}
}  // namespace

UnitError::UnitError(std::string_view text, std::string reason)
    : std::runtime_error(quoted_with(text, reason)), reason_(std::move(reason)) {}

double parse_as(std::string_view text, Dimension expected) {
  const Quantity quantity = parse_quantity(text);
  if (quantity.dimension != expected) {
    throw UnitError("expected " + describe(expected) + ", got " + describe(quantity.dimension) + " in \"" +
                    clipped(text) + "\"");
  }
  return quantity.value;
}

std::string si_unit(Dimension d) {
  struct Named {
    Dimension dimension;
    const char* unit;
  };
  static constexpr std::array<Named, 14> named{{
      {dims::dimensionless, "1"},
      {dims::length, "m"},
      {dims::mass, "kg"},
      {dims::time, "s"},
      {dims::area, "m^2"},
      {dims::velocity, "m/s"},
      {dims::frequency, "1/s"},
      {dims::force, "N"},
      {dims::force_rate, "N/s"},
      {dims::stress, "Pa"},
      {dims::stress_rate, "Pa/s"},
      {dims::density, "kg/m^3"},
      {dims::angle, "rad"},
      {dims::angular_velocity, "rad/s"},
  }};
  for (const auto& entry : named) {
    if (entry.dimension == d) return entry.unit;
  }
  std::string out;
  const auto append = [&out](const char* base, int exponent) {
    if (exponent == 0) return;
    if (!out.empty()) out += '*';
    out += base;
    if (exponent != 1) out.append("^").append(std::to_string(exponent));
  };
  append("m", d.m);
  append("kg", d.kg);
  append("s", d.s);
  append("rad", d.rad);
  return out;
}

std::string describe(Dimension d) {
  struct Noun {
    Dimension dimension;
    const char* noun;
  };
  static constexpr std::array<Noun, 14> nouns{{
      {dims::dimensionless, "a dimensionless number"},
      {dims::length, "a length"},
      {dims::mass, "a mass"},
      {dims::time, "a time"},
      {dims::area, "an area"},
      {dims::velocity, "a speed"},
      {dims::frequency, "a frequency or rate"},
      {dims::force, "a force"},
      {dims::force_rate, "a force rate"},
      {dims::stress, "a stress"},
      {dims::stress_rate, "a stress rate"},
      {dims::density, "a density"},
      {dims::angle, "an angle"},
      {dims::angular_velocity, "an angular velocity"},
  }};
  for (const auto& entry : nouns) {
    if (entry.dimension == d) return std::string(entry.noun) + " (" + si_unit(d) + ")";
  }
  return "a quantity in " + si_unit(d);
}

}  // namespace pressrig::units
