// Line framing of the pressrig wire protocol (docs/wire-protocol.md, "Framing"): every line is
// `BODY*CCCC\n`, BODY printable ASCII (0x20..0x7E), CCCC the CRC-16/CCITT-FALSE of BODY in upper-case hex,
// at most max_line_length bytes before the LF. A CR before the LF is tolerated.
//
// Standard library only; shared by the host driver and the frame server. Nothing here throws on bad bytes:
// every problem is a LineStatus. LineSplitter is a value owned by one reader thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace pressrig::wire {

inline constexpr int protocol_version = 1;
inline constexpr std::size_t max_line_length = 1024;  // bytes before the LF, checksum included

enum class LineStatus : std::uint8_t {
  ok,
  too_long,          // more than max_line_length bytes before a LF (the rest up to the LF is discarded)
  bad_character,     // a byte outside 0x20..0x7E (NUL, control, 8-bit)
  missing_checksum,  // no `*CCCC` at the end
  bad_checksum,      // the CRC does not match: the line was corrupted on the way
};

std::string to_string(LineStatus status);

std::uint16_t crc16(std::string_view bytes);

// BODY -> "BODY*CCCC\n". The caller keeps BODY printable and short enough (the message encoders do).
std::string seal(std::string_view body);

// Checks one line (without its LF) and yields its BODY.
LineStatus unseal(std::string_view line, std::string_view& body);

// Cuts a byte stream into lines. Memory stays bounded whatever arrives: an over-long line is dropped as it
// streams in, and reported once, as too_long, as soon as it is longer than max_line_length (or at its LF,
// when that comes in the same bytes); what is left of it up to its LF is skipped.
class LineSplitter {
 public:
  void feed(const char* data, std::size_t size);
  void feed(std::string_view bytes) { feed(bytes.data(), bytes.size()); }

  // Takes the next complete line (without LF/CR) into `line`; false when none is complete. `overflowed` is
  // set when the line was too long (its content is then empty).
  bool next(std::string& line, bool& overflowed);

  std::size_t buffered() const { return buffer_.size() - read_; }

 private:
  std::string buffer_;
  std::size_t read_ = 0;
  std::size_t scanned_ = 0;  // bytes after read_ already searched for a LF
  bool discarding_ = false;  // inside an over-long line
};

}  // namespace pressrig::wire
