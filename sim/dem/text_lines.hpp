// Line-by-line reading of the packing files' text: lines of bounded length, '#' comments, and
// whitespace-separated fields read as numbers with std::from_chars.
//
// from_chars rather than a stringstream per line: the same correctly rounded doubles, and a million-grain
// LAMMPS file read in 1.5 s instead of 4.3 s. A line longer than max_line_length is refused instead of read
// whole, so a damaged file (one multi-gigabyte "line") cannot exhaust memory.
//
// Lifecycle: a LineReader reads one stream from its current position to its end; the views it returns stay
// valid until its next call. LineFields parses one view, which must outlive it. One thread each.
#pragma once

#include <cstddef>
#include <cstdint>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

namespace pressrig::dem {

inline constexpr std::size_t max_line_length = 65536;  // characters, without the line break

class LineReader {
 public:
  // `source` names the input in error messages ("FILE:LINE: ...").
  LineReader(std::istream& in, std::string source);

  // The next line, comment included, and false at the end of the input. Throws std::runtime_error naming
  // the line when it is longer than max_line_length.
  bool next_line(std::string_view& line);
  // The next line with content: its comment ('#' to the end) stripped, not blank. False at the end.
  bool next_body(std::string_view& body);

  std::string_view line() const { return line_; }  // the last line read, comment included
  std::size_t line_number() const { return line_number_; }
  const std::string& source() const { return source_; }
  // Throws std::runtime_error("packing reader: SOURCE:LINE: what").
  [[noreturn]] void fail(const std::string& what) const { fail_at(line_number_, what); }
  [[noreturn]] void fail_at(std::size_t line_number, const std::string& what) const;

 private:
  std::istream& in_;
  std::string source_;
  std::vector<char> buffer_;
  std::string_view line_;
  std::size_t line_number_ = 0;
};

class LineFields {
 public:
  explicit LineFields(std::string_view text) : rest_(text) {}

  // The next whitespace-separated field; false when none is left.
  bool next(std::string_view& field);
  // The next field as a number: false when none is left, or when the field is not wholly a number of that
  // type within its range (a leading '+' is allowed, as strtod allows it).
  bool next(double& value);
  bool next(std::int64_t& value);
  bool empty();  // no field left

 private:
  std::string_view rest_;
};

}  // namespace pressrig::dem
