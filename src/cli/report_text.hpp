// Numbers in the reports of `pressrig inspect`, for press runs and DEM runs alike: six significant digits
// with the unit written out, and integer attributes read back from the decimal text the run-file readers
// give. Stateless; any thread.
#pragma once

#include <charconv>
#include <cstdio>
#include <string>

namespace pressrig::cli {

inline std::string plain_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

inline std::string number(double value, const char* unit) { return plain_number(value) + " " + unit; }

// 0 when `text` is empty or not a number.
template <typename Integer>
Integer integer_from_text(const std::string& text) {
  Integer value = 0;
  std::from_chars(text.data(), text.data() + text.size(), value);
  return value;
}

}  // namespace pressrig::cli
