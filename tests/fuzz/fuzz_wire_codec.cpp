// Fuzz target: the wire codec on both sides of the link. Each input line is taken as a message body, so the
// fuzzer reaches the grammar past the CRC (only printable ones: what unseal passes), and decoded as a host's
// command and as a frame's line; the whole input also goes through the line splitter and unseal as bytes off
// the wire. Nothing here may throw, a refusal says why, and whatever decodes is a message the encoder writes
// again and that reads back as the same message (its free text in its shown form).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "drivers/wire/line_framing.hpp"
#include "drivers/wire/wire_messages.hpp"
#include "drivers/wire/wire_text.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace pressrig;

std::string encoded(const wire::FrameLine& line) {
  switch (line.type) {
    case wire::FrameLine::Type::reply: return wire::encode(line.reply);
    case wire::FrameLine::Type::sample: return wire::encode(line.sample);
    case wire::FrameLine::Type::event: return wire::encode(line.event);
    case wire::FrameLine::Type::clock: return wire::encode_clock(line.clock);
  }
  return {};
}

// A frame's free text is decoded into the form it is shown and filed in, with every byte that is not
// printable, and each backslash, written as \xNN (wire::printable). So a line that reads back decodes to
// its texts in that form once more, not to themselves: "ERR 31 a\b" reads as "a\x5Cb", then "a\x5Cx5Cb".
wire::FrameLine shown_once_more(wire::FrameLine line) {
  line.reply.message = wire::printable(line.reply.message);
  for (auto& field : line.reply.fields) field.second = wire::printable(field.second);
  line.event.message = wire::printable(line.event.message);
  return line;
}

void decode_body(std::string_view body) {
  // The decoders see only what unseal() passed: printable ASCII.
  for (const char c : body)
    if (c < 0x20 || c > 0x7E) return;
  std::string detail;
  wire::Command command;
  if (wire::decode_command(body, command, detail) == wire::DecodeStatus::ok) {
    const std::string again = wire::encode(command);
    wire::Command reread;
    fuzz::require(wire::decode_command(again, reread, detail) == wire::DecodeStatus::ok,
                  "an encoded command decodes");
    fuzz::require(wire::encode(reread) == again, "a command reads back as itself");
  } else {
    fuzz::require(!detail.empty(), "a refused command says why");
  }
  wire::FrameLine line;
  detail.clear();
  if (wire::decode_frame_line(body, line, detail) != wire::DecodeStatus::ok) {
    fuzz::require(!detail.empty(), "a refused frame line says why");
  } else {
    const std::string again = encoded(line);
    wire::FrameLine reread;
    fuzz::require(wire::decode_frame_line(again, reread, detail) == wire::DecodeStatus::ok,
                  "an encoded frame line decodes");
    fuzz::require(encoded(reread) == encoded(shown_once_more(line)), "a frame line reads back as itself");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  std::size_t begin = 0;
  while (begin <= input.size()) {
    std::size_t end = input.find('\n', begin);
    if (end == std::string_view::npos) end = input.size();
    decode_body(input.substr(begin, end - begin));
    begin = end + 1;
  }
  wire::LineSplitter splitter;
  splitter.feed(input);
  std::string line;
  bool overflowed = false;
  while (splitter.next(line, overflowed)) {
    fuzz::require(line.size() <= wire::max_line_length, "a split line is at most the longest line");
    std::string_view body;
    if (!overflowed && wire::unseal(line, body) == wire::LineStatus::ok) decode_body(body);
  }
  return 0;
}
