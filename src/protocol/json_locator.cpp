#include "protocol/json_locator.hpp"

#include <set>

namespace pressrig::protocol {
namespace {

// A recursive-descent walk over JSON text that records where each value starts. It does not validate beyond
// what it needs to find value boundaries; the text has already been parsed by a real parser.
class Scanner {
 public:
  Scanner(std::string_view text, std::map<std::string, TextLocation>& locations,
          std::vector<std::string>& duplicates)
      : text_(text), locations_(locations), duplicates_(duplicates) {}

  void run() {
    // Editors on Windows may start a UTF-8 file with a byte-order mark; the JSON parser skips it, and so
    // must the locator, or every location would be the file's first character.
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;
    skip_whitespace();
    value("");
  }

 private:
  bool at_end() const { return pos_ >= text_.size(); }
  char peek() const { return at_end() ? '\0' : text_[pos_]; }

  void advance() {
    if (at_end()) return;
    const auto byte = static_cast<unsigned char>(text_[pos_]);
    if (byte == '\n') {
      ++line_;
      column_ = 1;
    } else if ((byte & 0xC0) != 0x80) {
      ++column_;  // count characters, not UTF-8 continuation bytes
    }
    ++pos_;
  }

  void skip_whitespace() {
    while (!at_end() && (peek() == ' ' || peek() == '\t' || peek() == '\n' || peek() == '\r')) advance();
  }

  bool value(const std::string& pointer) {
    if (at_end()) return false;
    locations_[pointer] = current_location();
    switch (peek()) {
      case '{': return object(pointer);
      case '[': return array(pointer);
      case '"': {
        std::string ignored;
        return string(ignored);
      }
      default:
        while (!at_end() && peek() != ',' && peek() != '}' && peek() != ']' && peek() != ' ' &&
               peek() != '\n' && peek() != '\t' && peek() != '\r') {
          advance();
        }
        return true;
    }
  }

  TextLocation current_location() const { return {line_, column_}; }

  bool object(const std::string& pointer) {
    advance();  // {
    std::set<std::string> seen;
    skip_whitespace();
    if (peek() == '}') {
      advance();
      return true;
    }
    while (!at_end()) {
      skip_whitespace();
      std::string key;
      if (peek() != '"' || !string(key)) return false;
      const std::string member = pointer + "/" + pointer_token(key);
      if (!seen.insert(key).second) duplicates_.push_back(member);
      skip_whitespace();
      if (peek() != ':') return false;
      advance();
      skip_whitespace();
      if (!value(member)) return false;
      skip_whitespace();
      if (peek() == ',') {
        advance();
        continue;
      }
      if (peek() == '}') {
        advance();
        return true;
      }
      return false;
    }
    return false;
  }

  bool array(const std::string& pointer) {
    advance();  // [
    skip_whitespace();
    if (peek() == ']') {
      advance();
      return true;
    }
    for (int index = 0; !at_end(); ++index) {
      skip_whitespace();
      if (!value(pointer + "/" + std::to_string(index))) return false;
      skip_whitespace();
      if (peek() == ',') {
        advance();
        continue;
      }
      if (peek() == ']') {
        advance();
        return true;
      }
      return false;
    }
    return false;
  }

  // Reads a string token; keys need their escapes resolved to build pointers (\uXXXX kept only for ASCII).
  bool string(std::string& out) {
    advance();  // opening quote
    while (!at_end()) {
      const char c = peek();
      if (c == '"') {
        advance();
        return true;
      }
      if (c == '\\') {
        advance();
        const char escaped = peek();
        advance();
        switch (escaped) {
          case 'n': out += '\n'; break;
          case 't': out += '\t'; break;
          case 'r': out += '\r'; break;
          case 'b': out += '\b'; break;
          case 'f': out += '\f'; break;
          case 'u': {
            std::string hex;
            for (int i = 0; i < 4 && !at_end(); ++i) {
              hex += peek();
              advance();
            }
            const unsigned long code = std::stoul(hex.empty() ? "0" : hex, nullptr, 16);
            out += code < 0x80 ? static_cast<char>(code) : '?';
            break;
          }
          default: out += escaped;
        }
        continue;
      }
      out += c;
      advance();
    }
    return false;
  }

  std::string_view text_;
  std::map<std::string, TextLocation>& locations_;
  std::vector<std::string>& duplicates_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int column_ = 1;
};

}  // namespace

JsonLocator JsonLocator::scan(std::string_view text) {
  JsonLocator locator;
  try {
    Scanner(text, locator.locations_, locator.duplicates_).run();
  } catch (const std::exception&) {
    // a malformed \u escape: keep the locations found so far
  }
  return locator;
}

TextLocation JsonLocator::find(const std::string& pointer) const {
  std::string current = pointer;
  while (true) {
    if (const auto it = locations_.find(current); it != locations_.end()) return it->second;
    if (current.empty()) return {};
    current.erase(current.rfind('/'));
  }
}

TextLocation location_of_offset(std::string_view text, std::size_t offset) {
  TextLocation location;
  const std::size_t start = text.substr(0, 3) == "\xEF\xBB\xBF" ? 3 : 0;  // a byte-order mark takes no column
  for (std::size_t i = start; i < offset && i < text.size(); ++i) {
    const auto byte = static_cast<unsigned char>(text[i]);
    if (byte == '\n') {
      ++location.line;
      location.column = 1;
    } else if ((byte & 0xC0) != 0x80) {
      ++location.column;
    }
  }
  return location;
}

std::string pointer_token(std::string_view key) {
  std::string token;
  for (const char c : key) {
    if (c == '~')
      token += "~0";
    else if (c == '/')
      token += "~1";
    else
      token += c;
  }
  return token;
}

}  // namespace pressrig::protocol
