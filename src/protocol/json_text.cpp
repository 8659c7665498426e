#include "protocol/json_text.hpp"

#include <charconv>
#include <cstdio>

namespace pressrig::protocol {

namespace {

// The offset of the first '[' or '{' (outside strings) that opens a level deeper than `max_depth`, or npos.
std::size_t offset_beyond_nesting(std::string_view text, std::size_t max_depth) {
  std::size_t depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;  // the escaped character cannot end the string
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth) return i;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return std::string_view::npos;
}

// nlohmann's message without its "[json.exception.parse_error.101] " prefix, and for a parse error without
// "parse error at line 3, column 5: " either (the loaders give the place themselves).
std::string without_prefix(std::string_view what, bool parse_error) {
  const auto cut = parse_error ? what.find(": ") : what.find("] ");
  return std::string(cut == std::string_view::npos ? what : what.substr(cut + 2));
}

// The first number token of `text` (outside strings, where every digit belongs to a number) for which
// `wanted(token)` holds, or an empty view.
template <class Predicate>
std::string_view find_number(std::string_view text, Predicate wanted) {
  const auto in_number = [](char c) {
    return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E';
  };
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '-' || (c >= '0' && c <= '9')) {
      std::size_t end = i;
      while (end < text.size() && in_number(text[end])) ++end;
      if (wanted(text.substr(i, end - i))) return text.substr(i, end - i);
      i = end - 1;
    }
  }
  return {};
}

// Where the number that a message quotes ("number overflow parsing '1e400'") is in `text`, or 0: nlohmann
// reports no offset for a number beyond a double's range. The number itself, not the first place its text
// appears: that was inside a string ("x1e400") as often.
std::size_t offset_of_quoted_number(std::string_view text, std::string_view message) {
  const auto open = message.find('\'');
  const auto close = open == std::string_view::npos ? open : message.find('\'', open + 1);
  if (close == std::string_view::npos || close == open + 1) return 0;
  const auto literal = message.substr(open + 1, close - open - 1);
  const auto found = find_number(text, [&](std::string_view token) { return token == literal; });
  return found.empty() ? 0 : static_cast<std::size_t>(found.data() - text.data());
}

// True for a number that is not zero as written but is 0 as a double (1e-400): nlohmann keeps it as 0.0, and
// a "to": 1e-400 became a target of 0, where the string "1e-400" is refused.
bool underflows(std::string_view token) {
  double value = 0.0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  return error == std::errc::result_out_of_range;  // (the parse has refused every number beyond the range)
}

constexpr unsigned no_control = 0x110000;

// The code of the control character that starts at text[i] (C0, DEL, or a C1 control U+0080..U+009F, whose
// UTF-8 is C2 80..C2 9F: U+009B begins an escape sequence on some terminals), or no_control.
unsigned control_code_at(std::string_view text, std::size_t i) {
  const auto byte = static_cast<unsigned char>(text[i]);
  if (byte < 0x20 || byte == 0x7F) return byte;
  if (byte == 0xC2 && i + 1 < text.size()) {
    const auto next = static_cast<unsigned char>(text[i + 1]);
    if (next >= 0x80 && next <= 0x9F) return next;
  }
  return no_control;
}

// The first control character of `text` as "U+001B", or "".
std::string control_character_in(std::string_view text, bool allow_line_breaks) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto byte = static_cast<unsigned char>(text[i]);
    if (allow_line_breaks && (byte == '\n' || byte == '\t' || byte == '\r')) continue;
    if (const unsigned code = control_code_at(text, i); code != no_control) {
      char name[8];
      std::snprintf(name, sizeof name, "U+%04X", code);
      return name;
    }
  }
  return "";
}

}  // namespace

std::optional<JsonTextProblem> parse_json_text(std::string_view text, nlohmann::json& document) {
  using Kind = JsonTextProblem::Kind;
  // A run or state file named where a protocol or a scene belongs: its bytes made "JSON nested deeper than 64
  // levels" or a syntax error of some line, which says nothing of the mistake.
  if (text.starts_with(std::string_view("\x89HDF\r\n\x1a\n", 8)))
    return JsonTextProblem{Kind::syntax, 0,
                           "an HDF5 file, not JSON text (a run file or a state file, where a protocol or a "
                           "scene belongs?)"};
  if (const auto deep = offset_beyond_nesting(text, max_json_nesting); deep != std::string_view::npos)
    return JsonTextProblem{Kind::too_deep, deep,
                           "JSON nested deeper than " + std::to_string(max_json_nesting) + " levels"};
  try {
    document = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& problem) {
    const std::size_t last_read = problem.byte > 0 ? problem.byte - 1 : 0;
    return JsonTextProblem{Kind::syntax, std::min(last_read, text.size()),
                           "JSON syntax error: " + displayable(without_prefix(problem.what(), true))};
  } catch (const nlohmann::json::exception& problem) {  // a number beyond a double's range
    return JsonTextProblem{
        Kind::out_of_range, offset_of_quoted_number(text, problem.what()),
        "JSON value out of range: " + shortened(without_prefix(problem.what(), false), 100)};
  }
  if (const auto tiny = find_number(text, underflows); !tiny.empty())
    return JsonTextProblem{Kind::out_of_range, static_cast<std::size_t>(tiny.data() - text.data()),
                           "JSON value out of range: '" + shortened(tiny, 60) +
                               "' is too small for a double (below about 5e-324): it would be 0"};
  return std::nullopt;
}

std::string control_character_problem(std::string_view text, bool allow_line_breaks) {
  const std::string found = control_character_in(text, allow_line_breaks);
  if (found.empty()) return "";
  return "the text holds a control character (" + found + ")" +
         (allow_line_breaks ? "; line breaks and tabs are fine" : "");
}

std::string quoted(const nlohmann::json& value) {
  // a --set value is the operator's bytes, not parsed JSON: invalid UTF-8 in it made dump() throw
  // (dump() escapes C0 controls; displayable() the C1 ones and DEL, which it leaves)
  return shortened(displayable(value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)), 60);
}

std::string quoted_text(std::string_view text) {
  return quoted(nlohmann::json(std::string(text)));
}

namespace {

// The length of the valid UTF-8 character that starts `text` (RFC 3629: no overlong forms, no surrogates,
// nothing above U+10FFFF), or 0.
std::size_t utf8_character_length(std::string_view text) {
  const auto at = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  const unsigned char lead = at(0);
  if (lead < 0x80) return 1;
  std::size_t length = 0;
  unsigned char low = 0x80, high = 0xBF;  // the range of the second byte
  if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3;
    if (lead == 0xE0) low = 0xA0;
    if (lead == 0xED) high = 0x9F;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4;
    if (lead == 0xF0) low = 0x90;
    if (lead == 0xF4) high = 0x8F;
  } else {
    return 0;
  }
  if (text.size() < length || at(1) < low || at(1) > high) return 0;
  for (std::size_t i = 2; i < length; ++i)
    if ((at(i) & 0xC0) != 0x80) return 0;
  return length;
}

}  // namespace

std::string displayable(std::string_view text) {
  std::string shown;
  shown.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t length = utf8_character_length(text.substr(i));
    const bool control = control_code_at(text, i) != no_control;
    if (length == 0 || control) {
      // a C1 control is two bytes, both written out; an invalid byte alone, and the scan goes on after it
      const std::size_t escaped = control && length == 2 ? 2 : 1;
      for (std::size_t k = 0; k < escaped; ++k) {
        char hex[5];
        std::snprintf(hex, sizeof hex, "\\x%02X", static_cast<unsigned char>(text[i + k]));
        shown += hex;
      }
      i += escaped;
    } else {
      shown.append(text.substr(i, length));
      i += length;
    }
  }
  return shown;
}

std::string shortened(std::string_view text, std::size_t max_bytes) {
  if (text.size() <= max_bytes) return std::string(text);
  std::size_t cut = max_bytes >= 3 ? max_bytes - 3 : 0;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  return std::string(text.substr(0, cut)) + "...";
}

}  // namespace pressrig::protocol
