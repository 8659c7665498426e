// FieldMap: the key=value tokens of one line, read once each; what is left unread is an error. Internal to
// the codec (wire_encode.cpp / wire_decode.cpp). Never throws: every take_* returns false and records why.
// Lifecycle: built from one line's tokens, read, and dropped with the line; a plain value, used by the one
// thread decoding that line.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "drivers/wire/wire_names.hpp"
#include "drivers/wire/wire_text.hpp"

namespace pressrig::wire {

class FieldMap {
 public:
  // Fails on a token without '=' or a key given twice.
  bool read(const std::vector<std::string_view>& tokens, std::size_t first) {
    for (std::size_t i = first; i < tokens.size(); ++i) {
      std::string_view key, value;
      if (!split_field(tokens[i], key, value)) {
        std::string why(clip(tokens[i]));  // built step by step: GCC 12 warns falsely on "\"" + string&&
        why += " is not key=value";
        return fail(std::move(why));
      }
      for (const auto& entry : entries_)
        if (entry.key == key) return fail("field " + std::string(key) + " given twice");
      entries_.push_back({key, value, false});
    }
    return true;
  }

  bool has(std::string_view key) const {
    for (const auto& entry : entries_)
      if (entry.key == key) return true;
    return false;
  }

  bool take_text(std::string_view key, std::string_view& value, bool required = false) {
    for (auto& entry : entries_) {
      if (entry.key != key) continue;
      entry.used = true;
      value = entry.value;
      return true;
    }
    return required ? fail("missing field " + std::string(key)) : true;
  }

  bool take_number(std::string_view key, double& value, bool required = false) {
    std::string_view text;
    if (!take_text(key, text, required)) return false;
    if (!has(key)) return true;
    return parse_number(text, value) || fail(std::string(key) + "=\"" + clip(text) + "\" is not a number");
  }

  template <typename Unsigned>
  bool take_unsigned(std::string_view key, Unsigned& value, bool required = false) {
    std::string_view text;
    if (!take_text(key, text, required)) return false;
    if (!has(key)) return true;
    std::uint64_t wide = 0;
    if (!parse_unsigned(text, wide) || wide > static_cast<std::uint64_t>(static_cast<Unsigned>(-1)))
      return fail(std::string(key) + "=\"" + clip(text) + "\" is not an unsigned integer in range");
    value = static_cast<Unsigned>(wide);
    return true;
  }

  template <typename Enum>
  bool take_name(std::string_view key, Enum& value, bool required = false) {
    std::string_view text;
    if (!take_text(key, text, required)) return false;
    if (!has(key)) return true;
    return parse_wire_name(text, value) ||
           fail(std::string(key) + "=\"" + clip(text) + "\" is not a known name");
  }

  // Every field must have been taken.
  bool finish() {
    for (const auto& entry : entries_)
      if (!entry.used) return fail("unknown field " + clip(entry.key));
    return true;
  }

  bool fail(std::string why) {
    if (error_.empty()) error_ = std::move(why);
    return false;
  }
  const std::string& error() const { return error_; }

  // what a message quotes of a token: 40 bytes at most, printable (wire_text.hpp)
  static std::string clip(std::string_view text) {
    return printable(text.size() <= 40 ? text : text.substr(0, 40)) + (text.size() <= 40 ? "" : "...");
  }

 private:
  struct Entry {
    std::string_view key;
    std::string_view value;
    bool used;
  };
  std::vector<Entry> entries_;
  std::string error_;
};

}  // namespace pressrig::wire
