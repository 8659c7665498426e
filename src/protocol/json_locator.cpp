#include "protocol/json_locator.hpp"

#include <algorithm>
#include <charconv>
#include <iterator>
#include <set>

namespace pressrig::protocol {
namespace {

// A recursive-descent walk over JSON text that records where each value starts. It does not validate beyond
// what it needs to find value boundaries; the text has already been parsed by a real parser.
class Scanner {
 public:
  using Node = JsonLocator::Node;
  using Container = JsonLocator::Container;

  Scanner(std::string_view text, std::vector<Container>& containers, std::vector<std::string>& duplicates)
      : text_(text), containers_(containers), duplicates_(duplicates) {}

  void run(Node& root) {
    // Editors on Windows may start a UTF-8 file with a byte-order mark; the JSON parser skips it, and so
    // must the locator, or every location would be the file's first character.
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;
    skip_whitespace();
    value(root);
  }

 private:
  // Where the scan is, for the pointer of a duplicate key: a member's key or an element's index.
  struct Step {
    const std::string* key;
    std::size_t index;
  };

  std::string pointer_here() const {
    std::string pointer;
    for (const Step& step : path_) {
      pointer += '/';  // (appended step by step: GCC 12 warns falsely on "/" + string&&)
      pointer += step.key ? pointer_token(*step.key) : std::to_string(step.index);
    }
    return pointer;
  }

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

  bool value(Node& out) {
    if (at_end()) return false;
    out.location = current_location();
    switch (peek()) {
      case '{': return object(out);
      case '[': return array(out);
      case '"': return string(nullptr);
      default:
        while (!at_end() && peek() != ',' && peek() != '}' && peek() != ']' && peek() != ' ' &&
               peek() != '\n' && peek() != '\t' && peek() != '\r') {
          advance();
        }
        return true;
    }
  }

  TextLocation current_location() const { return {line_, column_}; }

  // (members are appended through the index: the recursion may grow containers_, which moves them)
  std::uint32_t new_container(bool is_object) {
    containers_.push_back({});
    containers_.back().is_object = is_object;
    return static_cast<std::uint32_t>(containers_.size() - 1);
  }

  bool object(Node& out) {
    advance();  // {
    const std::uint32_t index = out.members = new_container(true);
    std::set<std::string> seen;
    skip_whitespace();
    if (peek() == '}') {
      advance();
      return true;
    }
    while (!at_end()) {
      skip_whitespace();
      std::string key;
      if (peek() != '"' || !string(&key)) return false;
      if (!seen.insert(key).second)
        duplicates_.push_back(pointer_here().append("/").append(pointer_token(key)));
      skip_whitespace();
      if (peek() != ':') return false;
      advance();
      skip_whitespace();
      Node member;
      path_.push_back({&key, 0});
      const bool read = value(member);
      path_.pop_back();
      containers_[index].members.push_back({std::move(key), member});
      if (!read) return false;
      skip_whitespace();
      if (peek() == ',') {
        advance();
        continue;
      }
      if (peek() == '}') {
        advance();
        sort_if_large(containers_[index]);
        return true;
      }
      return false;
    }
    return false;
  }

  // A large object is looked up by binary search: a diagnostic for each of 100 000 unknown keys would
  // otherwise search them all each time.
  static void sort_if_large(Container& object) {
    if (object.members.size() <= 16) return;
    std::stable_sort(object.members.begin(), object.members.end(),
                     [](const auto& a, const auto& b) { return a.key < b.key; });
    object.sorted = true;
  }

  bool array(Node& out) {
    advance();  // [
    const std::uint32_t index = out.members = new_container(false);
    skip_whitespace();
    if (peek() == ']') {
      advance();
      return true;
    }
    for (std::size_t position = 0; !at_end(); ++position) {
      skip_whitespace();
      Node element;
      path_.push_back({nullptr, position});
      const bool read = value(element);
      path_.pop_back();
      containers_[index].elements.push_back(element);
      if (!read) return false;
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
  bool string(std::string* out) {  // out == nullptr: a value's string, skipped
    advance();  // opening quote
    while (!at_end()) {
      const char c = peek();
      if (c == '"') {
        advance();
        return true;
      }
      if (c == '\\' && !out) {  // the escaped character cannot end the string; \uXXXX's digits cannot either
        advance();
        advance();
        continue;
      }
      if (c == '\\') {
        advance();
        const char escaped = peek();
        advance();
        switch (escaped) {
          case 'n': *out += '\n'; break;
          case 't': *out += '\t'; break;
          case 'r': *out += '\r'; break;
          case 'b': *out += '\b'; break;
          case 'f': *out += '\f'; break;
          case 'u':
            if (!unicode_escape(*out)) return false;
            break;
          default: *out += escaped;
        }
        continue;
      }
      if (out) *out += c;
      advance();
    }
    return false;
  }

  std::string_view text_;
  std::vector<Container>& containers_;
  std::vector<std::string>& duplicates_;
  std::vector<Step> path_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int column_ = 1;
};

}  // namespace

JsonLocator JsonLocator::scan(std::string_view text) {
  JsonLocator locator;
  try {
    Scanner(text, locator.containers_, locator.duplicates_).run(locator.root_);
  } catch (const std::exception&) {
    // out of memory for a huge file: keep the locations found so far
  }
  return locator;
}

namespace {

// A pointer token with "~1" and "~0" undone.
std::string unescaped(std::string_view token) {
  std::string key;
  for (std::size_t i = 0; i < token.size(); ++i) {
    if (token[i] == '~' && i + 1 < token.size() && (token[i + 1] == '0' || token[i + 1] == '1')) {
      key += token[++i] == '0' ? '~' : '/';
    } else {
      key += token[i];
    }
  }
  return key;
}

const JsonLocator::Node* member_of(const JsonLocator::Container& container, std::string_view token) {
  if (container.is_object) {
    const std::string key = unescaped(token);
    const auto& members = container.members;
    if (container.sorted) {
      const auto last =
          std::upper_bound(members.begin(), members.end(), key,
                           [](const std::string& k, const auto& member) { return k < member.key; });
      return last != members.begin() && std::prev(last)->key == key ? &std::prev(last)->node : nullptr;
    }
    for (auto member = members.rbegin(); member != members.rend(); ++member)  // the last of a duplicate key
      if (member->key == key) return &member->node;
    return nullptr;
  }
  std::size_t index = 0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), index);
  if (token.empty() || error != std::errc{} || end != token.data() + token.size()) return nullptr;
  return index < container.elements.size() ? &container.elements[index] : nullptr;
}

}  // namespace

TextLocation JsonLocator::find(const std::string& pointer) const {
  const Node* node = &root_;
  for (std::size_t at = 0; at < pointer.size() && node->members != no_members;) {
    const std::size_t end = std::min(pointer.find('/', at + 1), pointer.size());
    const Node* next =
        member_of(containers_[node->members], std::string_view(pointer).substr(at + 1, end - at - 1));
    if (!next) break;
    node = next;
    at = end;
  }
  return node->location;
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
