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

  // Four hex digits of a \u escape, or -1.
  long hex4() {
    long code = 0;
    for (int i = 0; i < 4; ++i, advance()) {
      const char c = peek();
      const int digit = c >= '0' && c <= '9'   ? c - '0'
                        : c >= 'a' && c <= 'f' ? c - 'a' + 10
                        : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                               : -1;
      if (digit < 0) return -1;
      code = code * 16 + digit;
    }
    return code;
  }

  static void append_utf8(std::string& out, unsigned long code) {
    if (code < 0x80) {
      out += static_cast<char>(code);
    } else if (code < 0x800) {
      out += static_cast<char>(0xC0 | (code >> 6));
      out += static_cast<char>(0x80 | (code & 0x3F));
    } else if (code < 0x10000) {
      out += static_cast<char>(0xE0 | (code >> 12));
      out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (code & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (code >> 18));
      out += static_cast<char>(0x80 | ((code >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (code & 0x3F));
    }
  }

  // The character of a \u escape whose "\u" has been read, a surrogate pair taken whole, as UTF-8; false for
  // bad hex. Decoded as the parser decodes it, so that a key's pointer is the one the compiler builds from
  // the parsed key: every non-ASCII escape had become '?', and "\u00e9" and "\u00e8" were one key twice.
  bool unicode_escape(std::string& out) {
    long code = hex4();
    if (code < 0) return false;
    if (code >= 0xD800 && code <= 0xDBFF && peek() == '\\' && pos_ + 1 < text_.size() &&
        text_[pos_ + 1] == 'u') {
      advance();
      advance();
      const long low = hex4();
      if (low < 0) return false;
      if (low >= 0xDC00 && low <= 0xDFFF) {
        code = 0x10000 + ((code - 0xD800) << 10) + (low - 0xDC00);
      } else {
        append_utf8(out, 0xFFFD);  // (the parser refuses a lone surrogate; this keeps going if it did not)
        code = low;
      }
    }
    append_utf8(out, code >= 0xD800 && code <= 0xDFFF ? 0xFFFD : static_cast<unsigned long>(code));
    return true;
  }

  // Reads a string token; keys need their escapes resolved to build pointers.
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
          case 'u':
            if (!unicode_escape(out)) return false;
            break;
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
