// The codec fed random and adversarial bytes: it must return a status for everything, never crash or hang,
// and keep its memory bounded. Fixed seeds, so a failure reproduces.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "drivers/wire/line_framing.hpp"
#include "drivers/wire/wire_messages.hpp"

namespace pressrig::wire {
namespace {

std::string encoded(const FrameLine& line) {
  switch (line.type) {
    case FrameLine::Type::reply: return encode(line.reply);
    case FrameLine::Type::sample: return encode(line.sample);
    case FrameLine::Type::event: return encode(line.event);
    case FrameLine::Type::clock: return encode_clock(line.clock);
  }
  return {};
}

// Runs one line through everything a receiver does with it; counts the lines that decoded.
struct Receiver {
  LineSplitter splitter;
  std::size_t lines = 0, decoded = 0, refused = 0;

  void feed(const std::string& bytes) {
    splitter.feed(bytes);
    std::string line;
    bool overflowed = false;
    while (splitter.next(line, overflowed)) {
      ++lines;
      EXPECT_LE(line.size(), max_line_length);
      if (overflowed) {
        ++refused;
        continue;
      }
      std::string_view body;
      if (unseal(line, body) != LineStatus::ok) {
        ++refused;
        continue;
      }
      decode(body);
    }
    EXPECT_LE(splitter.buffered(), 2 * max_line_length + bytes.size());
  }

  void decode(std::string_view body) {
    Command command;
    FrameLine frame_line;
    std::string detail;
    const bool as_command = decode_command(body, command, detail) == DecodeStatus::ok;
    if (!as_command) {
      EXPECT_FALSE(detail.empty());
    }
    const bool as_frame_line = decode_frame_line(body, frame_line, detail) == DecodeStatus::ok;
    // What decodes is a message the encoder can write again, which reads back as the same message: a
    // decoder that took a line's junk for values would fail here.
    if (as_command) {
      const std::string again = encode(command);
      Command reread;
      ASSERT_EQ(decode_command(again, reread, detail), DecodeStatus::ok)
          << body << " -> " << again << ": " << detail;
      EXPECT_EQ(encode(reread), again) << body;
    }
    if (as_frame_line) {
      const std::string again = encoded(frame_line);
      FrameLine reread;
      ASSERT_EQ(decode_frame_line(again, reread, detail), DecodeStatus::ok)
          << body << " -> " << again << ": " << detail;
      EXPECT_EQ(encoded(reread), again) << body;
    }
    if (as_command || as_frame_line) {
      ++decoded;
    } else {
      ++refused;
    }
  }
};

std::vector<std::string> valid_bodies() {
  Command queue;
  queue.id = 11;
  queue.verb = Verb::queue;
  queue.segment.kind = frame::SegmentKind::ramp;
  queue.segment.target = 1e-3;
  queue.segment.rate = 1e-5;
  queue.segment.until = {{frame::Channel::load, frame::Comparison::greater_equal, 1000.0}};
  Command limit;
  limit.verb = Verb::limit;
  limit.limit.upper = 3e5;
  frame::Sample sample{5, 0.005, 1e-6, 12.5, 1e-5, 1e-6, frame::ControlMode::position, 0};
  frame::FrameEvent event;
  event.kind = frame::FrameEventKind::segment_done;
  event.message = "done";
  Reply reply;
  reply.id = 4;
  reply.fields = {{"t", "0.5"}};
  return {encode(queue), encode(limit),     encode(sample), encode(event),
          encode(reply), encode_clock(1.5), "1 PING"};
}

TEST(CodecFuzz, RandomBytesNeverCrashAndNeverDecodeAsValid) {
  std::mt19937_64 random(20261215);
  Receiver receiver;
  for (int round = 0; round < 2000; ++round) {
    std::string bytes(std::uniform_int_distribution<int>(0, 3000)(random), '\0');
    for (char& c : bytes) c = static_cast<char>(random());
    receiver.feed(bytes);
  }
  EXPECT_GT(receiver.lines, 0u);
  EXPECT_EQ(receiver.decoded,
            0u);  // a 16-bit CRC on top of a strict grammar: random bytes do not get through
}

TEST(CodecFuzz, MutatedValidLinesAreRefusedOrDecodeCleanly) {
  std::mt19937_64 random(7);
  const std::vector<std::string> bodies = valid_bodies();
  Receiver receiver;
  const std::string alphabet = "0123456789.-+eE =,<>*%?abcdefnqirtSERCOK\x7f";
  for (int round = 0; round < 20000; ++round) {
    std::string body = bodies[random() % bodies.size()];
    const int edits = 1 + static_cast<int>(random() % 4);
    for (int e = 0; e < edits && !body.empty(); ++e) {
      const std::size_t at = random() % body.size();
      switch (random() % 4) {
        case 0: body[at] = alphabet[random() % alphabet.size()]; break;
        case 1: body.erase(at, 1 + random() % 8); break;
        case 2: body.insert(at, std::string(1 + random() % 3, alphabet[random() % alphabet.size()])); break;
        case 3: body = body.substr(0, at); break;
      }
    }
    // Re-sealed, so the mutation reaches the decoder instead of stopping at the checksum.
    receiver.feed(round % 2 ? seal(body) : body + "\n");
  }
  EXPECT_EQ(receiver.lines, 20000u);
  EXPECT_GT(receiver.refused, 0u);
  EXPECT_GT(receiver.decoded, 100u) << "enough mutations decode for their round trips to say something";
}

TEST(CodecFuzz, AdversarialInputsGetACleanError) {
  Receiver receiver;
  const std::string huge_number = "1" + std::string(500, '0');
  const std::vector<std::string> adversarial{
      std::string(1 << 20, 'A'),          // 1 MB without a LF
      std::string(5000, '\n'),            // empty lines
      std::string("1 PI\0NG", 7) + "\n",  // NUL inside
      seal(std::string("1 PI\0NG", 7)),
      seal("S 1 " + huge_number + " 0 0 0 0 position 0"),  // huge numbers
      seal("1 CREDIT n=99999999999999999999999"),
      seal("1 QUEUE kind=ramp mode=position tag=0 rate=1e308 target=-1e309"),
      seal("1 QUEUE kind=ramp mode=position tag=0 until=" + std::string(900, ',')),
      seal("R 1 OK " + std::string(900, '=')),
      seal("E fault 0 0 stopped 0 nan %"),
      seal("E fault 0 0 stopped 0 nan %G0"),
      "1 PING*",  // partial frames
      "1 PING*29",
      "*\n",
      "\r\r\r\n",
  };
  for (const std::string& bytes : adversarial) receiver.feed(bytes);
  receiver.feed("\n");  // ends any partial frame
  EXPECT_EQ(receiver.decoded, 0u);
  EXPECT_GT(receiver.refused, 5000u);
}

}  // namespace
}  // namespace pressrig::wire
