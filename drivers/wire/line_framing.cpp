#include "drivers/wire/line_framing.hpp"

#include <array>
#include <cstring>

namespace pressrig::wire {

std::string to_string(LineStatus status) {
  switch (status) {
    case LineStatus::ok: return "ok";
    case LineStatus::too_long: return "line too long";
    case LineStatus::bad_character: return "non-printable byte in line";
    case LineStatus::missing_checksum: return "line without checksum";
    case LineStatus::bad_checksum: return "checksum mismatch";
  }
  return "unknown line status";
}

std::uint16_t crc16(std::string_view bytes) {
  std::uint16_t crc = 0xFFFF;
  for (const char c : bytes) {
    crc ^= static_cast<std::uint16_t>(static_cast<unsigned char>(c) << 8);
    for (int bit = 0; bit < 8; ++bit)
      crc = (crc & 0x8000) ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021)
                           : static_cast<std::uint16_t>(crc << 1);
  }
  return crc;
}

namespace {

constexpr std::array<char, 16> hex_digits{'0', '1', '2', '3', '4', '5', '6', '7',
                                          '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

std::string seal(std::string_view body) {
  const std::uint16_t crc = crc16(body);
  std::string line;
  line.reserve(body.size() + 6);
  line.append(body);
  line.push_back('*');
  for (int shift = 12; shift >= 0; shift -= 4) line.push_back(hex_digits[(crc >> shift) & 0xF]);
  line.push_back('\n');
  return line;
}

LineStatus unseal(std::string_view line, std::string_view& body) {
  if (line.size() > max_line_length) return LineStatus::too_long;
  for (const char c : line)
    if (c < 0x20 || c > 0x7E) return LineStatus::bad_character;
  if (line.size() < 5 || line[line.size() - 5] != '*') return LineStatus::missing_checksum;
  std::uint16_t sent = 0;
  for (std::size_t i = line.size() - 4; i < line.size(); ++i) {
    const int digit = hex_value(line[i]);
    if (digit < 0) return LineStatus::missing_checksum;
    sent = static_cast<std::uint16_t>((sent << 4) | digit);
  }
  body = line.substr(0, line.size() - 5);
  if (crc16(body) != sent) return LineStatus::bad_checksum;
  return LineStatus::ok;
}

void LineSplitter::feed(const char* data, std::size_t size) {
  if (read_ > 0 && read_ == buffer_.size()) {
    buffer_.clear();
    read_ = 0;
    scanned_ = 0;
  }
  buffer_.append(data, size);
}

bool LineSplitter::next(std::string& line, bool& overflowed) {
  std::size_t lf = buffer_.find('\n', read_ + scanned_);
  if (discarding_ && lf != std::string::npos) {
    // The rest of an over-long line, reported already: skip it.
    discarding_ = false;
    read_ = lf + 1;
    scanned_ = 0;
    lf = buffer_.find('\n', read_);
  }
  if (lf == std::string::npos) {
    scanned_ = buffer_.size() - read_;
    if (discarding_ || scanned_ > max_line_length + 1) {
      // Over-long: forget what we have of it and keep discarding until its LF. It is reported now, not when
      // its LF comes: a peer streaming bytes with no LF at all had read as a silent link.
      const bool first = !discarding_;
      discarding_ = true;
      buffer_.clear();
      read_ = 0;
      scanned_ = 0;
      if (first) {
        overflowed = true;
        line.clear();
        return true;
      }
    } else if (read_ > 4096) {
      buffer_.erase(0, read_);
      read_ = 0;
    }
    return false;
  }
  std::size_t end = lf;
  if (end > read_ && buffer_[end - 1] == '\r') --end;
  overflowed = end - read_ > max_line_length;
  if (overflowed)
    line.clear();
  else
    line.assign(buffer_, read_, end - read_);
  read_ = lf + 1;
  scanned_ = 0;
  return true;
}

}  // namespace pressrig::wire
