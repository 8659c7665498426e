// Parsing the text of a JSON file (a protocol, a scene) with the checks every loader needs before it looks at
// the values: nesting depth, syntax, and numbers a double cannot hold. Configuration-time code, called on the
// loading thread; no state.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace pressrig::protocol {

// Deeper nesting is refused before parsing: the locator and nlohmann's dump() recurse once per level, and
// 30 000 nested arrays overflowed the stack.
inline constexpr std::size_t max_json_nesting = 64;

struct JsonTextProblem {
  enum class Kind { too_deep, syntax, out_of_range };
  Kind kind;
  // 0-based byte offset in the text: the bracket that goes too deep, the last character the parser read
  // (syntax; a loader may move back to the start of the token), or the literal that is out of range
  std::size_t offset;
  std::string message;  // "JSON nested deeper than 64 levels", "JSON syntax error: ...", "JSON value out of
                        // range: ..."
};

// Parses `text` into `document`, or says why it cannot (an HDF5 file, named by mistake, is said to be one).
std::optional<JsonTextProblem> parse_json_text(std::string_view text, nlohmann::json& document);

// The JSON text of a value for a message, cut to 60 bytes, as displayable() shows it: a terminal shows the
// message, and a value may hold an escape sequence.
std::string quoted(const nlohmann::json& value);
// A text quoted so: "\"pause\"", "\"\\u001b]0;...\"" (a kind, a key, a condition as written).
std::string quoted_text(std::string_view text);

// For a text field holding a control character ("the text holds a control character (U+001B)"), or "" when
// it holds none. C0, DEL and C1 (U+0080..U+009F) count; `allow_line_breaks` lets newlines and tabs through (a
// description). Names are printed on terminals, where an escape sequence would act, and stored in HDF5
// attributes, where a NUL would cut them.
std::string control_character_problem(std::string_view text, bool allow_line_breaks = false);

// `text` as it may be shown on a terminal and kept in a JSON report: valid UTF-8 characters kept, every other
// byte (an invalid sequence, a C0 or C1 control, DEL) written as "\xNN". A parser's message quotes the bytes
// it last read, which in a damaged file may be anything.
std::string displayable(std::string_view text);

// `text` cut to at most `max_bytes` (with "..."), at a character boundary so that it stays valid UTF-8: for
// values quoted in messages, which may be 20 kB long.
std::string shortened(std::string_view text, std::size_t max_bytes);

}  // namespace pressrig::protocol
