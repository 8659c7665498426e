// Maps every value of a JSON text to the line and column where it starts, found by JSON pointer, so that
// diagnostics about parsed values can point into the file (nlohmann::json keeps no positions).
//
// Built once per file on the loading thread, read-only afterwards. Assumes the text is syntactically valid
// JSON (parse it with nlohmann first); on malformed input it stops scanning and keeps what it found.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace pressrig::protocol {

struct TextLocation {
  int line = 1;
  int column = 1;
};

class JsonLocator {
 public:
  static JsonLocator scan(std::string_view text);

  // Location of the value at `pointer`, or of its nearest ancestor that exists.
  TextLocation find(const std::string& pointer) const;
  // Pointers of object members whose key appeared more than once (JSON parsers silently keep the last).
  const std::vector<std::string>& duplicate_keys() const { return duplicates_; }

  static constexpr std::uint32_t no_members = 0xFFFFFFFF;
  // A value's place and, for an object or an array, the index of its members in containers_.
  struct Node {
    TextLocation location;
    std::uint32_t members = no_members;
  };
  struct Member {
    std::string key;
    Node node;
  };
  struct Container {
    bool is_object = false;
    bool sorted = false;          // members sorted by key (stably: the last of equal keys is the one kept)
    std::vector<Member> members;  // an object's
    std::vector<Node> elements;   // an array's
  };

 private:
  // A tree of locations, not a map from every value's pointer string: a 16 MB comment of 7.9 million zeros
  // in nested arrays took 1.94 GB as pointer strings; a pointer is resolved when a diagnostic asks.
  Node root_;
  std::vector<Container> containers_;
  std::vector<std::string> duplicates_;
};

// Line and column of a byte offset (0-based) in `text`.
TextLocation location_of_offset(std::string_view text, std::size_t offset);

// Escapes a key for use as a JSON pointer token ("~" -> "~0", "/" -> "~1").
std::string pointer_token(std::string_view key);

}  // namespace pressrig::protocol
