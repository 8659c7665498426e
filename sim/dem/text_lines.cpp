#include "sim/dem/text_lines.hpp"

#include <charconv>
#include <stdexcept>

namespace pressrig::dem {

namespace {

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

// from_chars takes no '+'; strtod and the stream extractors the readers used before did.
std::string_view without_plus(std::string_view field) {
  return field.size() > 1 && field.front() == '+' && field[1] != '-' && field[1] != '+' ? field.substr(1)
                                                                                        : field;
}

template <class Number>
bool parse_whole(std::string_view field, Number& value) {
  field = without_plus(field);
  Number parsed{};
  const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), parsed);
  if (error != std::errc{} || end != field.data() + field.size()) return false;
  value = parsed;
  return true;
}

}  // namespace

LineReader::LineReader(std::istream& in, std::string source)
    : in_(in), source_(std::move(source)), buffer_(max_line_length + 1) {}

void LineReader::fail_at(std::size_t line_number, const std::string& what) const {
  // Line 0 is the file as a whole (nothing read yet, or it is empty): no line to name.
  const std::string place = line_number == 0 ? source_ : source_ + ":" + std::to_string(line_number);
  throw std::runtime_error("packing reader: " + place + ": " + what);
}

bool LineReader::next_line(std::string_view& line) {
  if (!in_.good()) return false;
  in_.getline(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  const auto extracted = static_cast<std::size_t>(in_.gcount());  // the line break counts when extracted
  if (extracted == 0 && in_.eof()) return false;
  ++line_number_;
  if (in_.fail() && !in_.eof()) fail("line longer than " + std::to_string(max_line_length) + " characters");
  const std::size_t length = in_.eof() ? extracted : extracted - 1;
  line_ = std::string_view(buffer_.data(), length);
  line = line_;
  return true;
}

bool LineReader::next_body(std::string_view& body) {
  std::string_view line;
  while (next_line(line)) {
    body = line.substr(0, line.find('#'));
    for (char c : body)
      if (!is_space(c)) return true;
  }
  return false;
}

bool LineFields::next(std::string_view& field) {
  std::size_t start = 0;
  while (start < rest_.size() && is_space(rest_[start])) ++start;
  if (start == rest_.size()) {
    rest_ = {};
    return false;
  }
  std::size_t end = start;
  while (end < rest_.size() && !is_space(rest_[end])) ++end;
  field = rest_.substr(start, end - start);
  rest_.remove_prefix(end);
  return true;
}

bool LineFields::next(double& value) {
  std::string_view field;
  return next(field) && parse_whole(field, value);
}

bool LineFields::next(std::int64_t& value) {
  std::string_view field;
  return next(field) && parse_whole(field, value);
}

bool LineFields::empty() {
  while (!rest_.empty() && is_space(rest_.front())) rest_.remove_prefix(1);
  return rest_.empty();
}

}  // namespace pressrig::dem
