// Messages: every command, reply, sample and event survives encode -> seal -> unseal -> decode exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "drivers/wire/line_framing.hpp"
#include "drivers/wire/wire_messages.hpp"
#include "drivers/wire/wire_text.hpp"

namespace pressrig::wire {
namespace {

std::string through_the_wire(const std::string& body) {
  const std::string line = seal(body);
  std::string_view out;
  EXPECT_EQ(unseal(std::string_view(line).substr(0, line.size() - 1), out), LineStatus::ok);
  EXPECT_LE(line.size() - 1, max_line_length);
  return std::string(out);
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b));
}

TEST(WireText, NumbersRoundTripBitForBit) {
  for (const double value :
       {0.0, -0.0, 1.0, 0.1, 1.0 / 3.0, 6.02214076e23, 4.9e-324, 1.7976931348623157e308, -2.5e-7,
        std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()}) {
    double back = 12345.0;
    ASSERT_TRUE(parse_number(format_number(value), back)) << format_number(value);
    EXPECT_TRUE(same_bits(value, back)) << format_number(value);
  }
  double nan_back = 0.0;
  ASSERT_TRUE(parse_number(format_number(std::nan("")), nan_back));
  EXPECT_TRUE(std::isnan(nan_back));
}

TEST(WireText, RejectsJunkAndOutOfRangeNumbers) {
  double value = 0.0;
  for (const char* bad : {"", "1e999", "-1e999", "1.0x", "0x10", "infinity", "nan(1)", "1,5", " 1", "--1",
                          "123456789012345678901234567890123456789012345678901234567890123456789"})
    EXPECT_FALSE(parse_number(bad, value)) << bad;
  std::uint64_t count = 0;
  EXPECT_FALSE(parse_unsigned("18446744073709551616", count));
  EXPECT_FALSE(parse_unsigned("-1", count));
  std::uint32_t small = 0;
  EXPECT_FALSE(parse_u32("4294967296", small));
  EXPECT_TRUE(parse_u32("4294967295", small));
}

TEST(WireText, EscapingRoundTripsAnyBytes) {
  std::string all;
  for (int c = 0; c < 256; ++c) all.push_back(static_cast<char>(c));
  for (const std::string& text : {std::string(), std::string("-"), std::string("a b%c*d=e"), all}) {
    const std::string escaped = escape(text);
    for (const char c : escaped) EXPECT_TRUE(c > 0x20 && c < 0x7F && c != ' ' && c != '*');
    std::string back;
    ASSERT_TRUE(unescape(escaped, back));
    EXPECT_EQ(back, text);
  }
  std::string out;
  EXPECT_FALSE(unescape("%4", out));
  EXPECT_FALSE(unescape("%zz", out));
  EXPECT_FALSE(unescape("", out));
}

TEST(WireMessages, QueueCommandCarriesEverySegmentField) {
  Command command;
  command.id = 42;
  command.verb = Verb::queue;
  frame::Segment& s = command.segment;
  s.kind = frame::SegmentKind::sine;
  s.mode = frame::ControlMode::load;
  s.target = 0.1;
  s.target_is_relative = true;
  s.rate = 2.19e-5;
  s.mean = 1013.5;
  s.amplitude = 1013.5;
  s.frequency = 1.0;
  s.cycles = 3600;
  s.duration = 3600.5;
  s.until = {{frame::Channel::strain, frame::Comparison::less_equal, -1e-3},
             {frame::Channel::load, frame::Comparison::greater_equal, 2.5e5}};
  s.stream_rate = 250.0;
  s.tag = 7;

  Command back;
  std::string detail;
  ASSERT_EQ(decode_command(through_the_wire(encode(command)), back, detail), DecodeStatus::ok) << detail;
  EXPECT_EQ(back.id, 42u);
  EXPECT_EQ(back.verb, Verb::queue);
  const frame::Segment& b = back.segment;
  EXPECT_EQ(b.kind, s.kind);
  EXPECT_EQ(b.mode, s.mode);
  EXPECT_TRUE(same_bits(b.target, s.target));
  EXPECT_TRUE(b.target_is_relative);
  EXPECT_TRUE(same_bits(b.rate, s.rate));
  EXPECT_TRUE(same_bits(b.mean, s.mean));
  EXPECT_TRUE(same_bits(b.amplitude, s.amplitude));
  EXPECT_TRUE(same_bits(b.frequency, s.frequency));
  EXPECT_EQ(b.cycles, 3600u);
  EXPECT_TRUE(same_bits(b.duration, s.duration));
  ASSERT_EQ(b.until.size(), 2u);
  EXPECT_EQ(b.until[0].channel, frame::Channel::strain);
  EXPECT_EQ(b.until[0].comparison, frame::Comparison::less_equal);
  EXPECT_TRUE(same_bits(b.until[0].threshold, -1e-3));
  EXPECT_EQ(b.until[1].comparison, frame::Comparison::greater_equal);
  EXPECT_EQ(b.stream_rate, 250.0);
  EXPECT_EQ(b.tag, 7u);
}

TEST(WireMessages, UnboundedRampKeepsItsNaNs) {
  Command command;
  command.verb = Verb::queue;
  command.segment.kind = frame::SegmentKind::ramp;
  command.segment.rate = 1e-5;
  Command back;
  std::string detail;
  ASSERT_EQ(decode_command(through_the_wire(encode(command)), back, detail), DecodeStatus::ok) << detail;
  EXPECT_TRUE(std::isnan(back.segment.target));
  EXPECT_TRUE(std::isnan(back.segment.duration));
  EXPECT_TRUE(back.segment.until.empty());
}

TEST(WireMessages, LimitSpecimenWatchdogCreditHelloRoundTrip) {
  Command limit;
  limit.id = 3;
  limit.verb = Verb::limit;
  limit.limit = {9, frame::Channel::position, -std::numeric_limits<double>::infinity(), 0.02,
                 frame::LimitAction::unload};
  Command back;
  std::string detail;
  ASSERT_EQ(decode_command(through_the_wire(encode(limit)), back, detail), DecodeStatus::ok) << detail;
  EXPECT_EQ(back.limit.id, 9u);
  EXPECT_EQ(back.limit.channel, frame::Channel::position);
  EXPECT_TRUE(std::isinf(back.limit.lower) && back.limit.lower < 0);
  EXPECT_EQ(back.limit.upper, 0.02);
  EXPECT_EQ(back.limit.action, frame::LimitAction::unload);

  Command specimen;
  specimen.verb = Verb::specimen;
  specimen.specimen = {0.0762, 2.027e-3, 355e-6};
  ASSERT_EQ(decode_command(through_the_wire(encode(specimen)), back, detail), DecodeStatus::ok) << detail;
  EXPECT_EQ(back.specimen.height, 0.0762);
  EXPECT_EQ(back.specimen.area, 2.027e-3);
  EXPECT_EQ(back.specimen.grain_diameter, 355e-6);

  Command credit;
  credit.verb = Verb::credit;
  credit.credit = 5;
  ASSERT_EQ(decode_command(through_the_wire(encode(credit)), back, detail), DecodeStatus::ok) << detail;
  EXPECT_EQ(back.credit, 5u);
  EXPECT_FALSE(verb_expects_reply(Verb::credit));

  Command hello;
  hello.verb = Verb::hello;
  ASSERT_EQ(decode_command(through_the_wire(encode(hello)), back, detail), DecodeStatus::ok) << detail;
  EXPECT_EQ(back.version, static_cast<std::uint32_t>(protocol_version));
}

TEST(WireMessages, SampleEventClockAndRepliesRoundTrip) {
  frame::Sample sample{
      123456789012ull, 12.345, 1.5e-4, 2026.5, -3.3e-6, 1.49e-4, frame::ControlMode::strain, 4};
  FrameLine line;
  std::string detail;
  ASSERT_EQ(decode_frame_line(through_the_wire(encode(sample)), line, detail), DecodeStatus::ok) << detail;
  ASSERT_EQ(line.type, FrameLine::Type::sample);
  EXPECT_EQ(line.sample.sequence, sample.sequence);
  EXPECT_TRUE(same_bits(line.sample.time, sample.time));
  EXPECT_TRUE(same_bits(line.sample.position, sample.position));
  EXPECT_TRUE(same_bits(line.sample.load, sample.load));
  EXPECT_TRUE(same_bits(line.sample.strain, sample.strain));
  EXPECT_TRUE(same_bits(line.sample.setpoint, sample.setpoint));
  EXPECT_EQ(line.sample.mode, frame::ControlMode::strain);
  EXPECT_EQ(line.sample.tag, 4u);

  frame::FrameEvent event;
  event.kind = frame::FrameEventKind::limit_tripped;
  event.time = 3.25;
  event.tag = 2;
  event.limit_id = 17;
  event.value = 3.1e5;
  event.message = "load 310 kN > 300 kN (upper)";
  ASSERT_EQ(decode_frame_line(through_the_wire(encode(event)), line, detail), DecodeStatus::ok) << detail;
  ASSERT_EQ(line.type, FrameLine::Type::event);
  EXPECT_EQ(line.event.kind, event.kind);
  EXPECT_TRUE(same_bits(line.event.time, event.time));
  EXPECT_EQ(line.event.tag, 2u);
  EXPECT_EQ(line.event.limit_id, 17u);
  EXPECT_TRUE(same_bits(line.event.value, event.value));
  EXPECT_EQ(line.event.message, event.message);

  frame::FrameEvent done;
  done.kind = frame::FrameEventKind::segment_done;
  done.time = 7.125;
  done.tag = 3;
  done.segment_end = frame::SegmentEnd::condition;
  ASSERT_EQ(decode_frame_line(through_the_wire(encode(done)), line, detail), DecodeStatus::ok) << detail;
  ASSERT_EQ(line.type, FrameLine::Type::event);
  EXPECT_EQ(line.event.kind, frame::FrameEventKind::segment_done);
  EXPECT_TRUE(same_bits(line.event.time, done.time));
  EXPECT_EQ(line.event.tag, 3u);
  EXPECT_EQ(line.event.segment_end, frame::SegmentEnd::condition);

  ASSERT_EQ(decode_frame_line(through_the_wire(encode_clock(0.30000000000000004)), line, detail),
            DecodeStatus::ok);
  EXPECT_EQ(line.type, FrameLine::Type::clock);
  EXPECT_TRUE(same_bits(line.clock, 0.30000000000000004));

  Reply error;
  error.id = 8;
  error.error = ErrorCode::wrong_state;
  error.message = "QUEUE before ACTIVATE";
  ASSERT_EQ(decode_frame_line(through_the_wire(encode(error)), line, detail), DecodeStatus::ok) << detail;
  EXPECT_EQ(line.reply.error, ErrorCode::wrong_state);
  EXPECT_EQ(line.reply.message, error.message);

  Reply ident;
  ident.id = 2;
  frame::FrameIdentity identity{"pressrig", "sim frame", "SIM 0001", "1.0", 3e5, 0.1, 0.01, 1000, 500};
  ident.fields = identity_fields(identity);
  ASSERT_EQ(decode_frame_line(through_the_wire(encode(ident)), line, detail), DecodeStatus::ok) << detail;
  frame::FrameIdentity back;
  ASSERT_TRUE(identity_from_fields(line.reply.fields, back, detail)) << detail;
  EXPECT_EQ(back.vendor, "pressrig");
  EXPECT_EQ(back.model, "sim frame");
  EXPECT_EQ(back.serial, "SIM 0001");
  EXPECT_EQ(back.firmware, "1.0");
  EXPECT_EQ(back.load_capacity, 3e5);
  EXPECT_EQ(back.stroke, 0.1);
  EXPECT_EQ(back.max_speed, 0.01);
  EXPECT_EQ(back.servo_rate, 1000.0);
  EXPECT_EQ(back.max_stream_rate, 500.0);
}

// The frame's free text reaches the terminal and the run file: whatever bytes a press escapes into an event's
// or an error's message (a terminal escape sequence, a byte that is not UTF-8, a backslash) come out as
// printable ASCII, each other byte as \xNN.
TEST(WireMessages, AFramesFreeTextComesOutPrintable) {
  EXPECT_EQ(printable("load 310 kN > 300 kN"), "load 310 kN > 300 kN");
  EXPECT_EQ(printable(std::string("\x1b[2J\x1b[31mHACKED\xff\\\n", 18)),
            "\\x1B[2J\\x1B[31mHACKED\\xFF\\x5C\\x0A");
  frame::FrameEvent event;
  event.kind = frame::FrameEventKind::fault;
  event.message = "\x1b[2Jamp\xff";
  FrameLine line;
  std::string detail;
  ASSERT_EQ(decode_frame_line(through_the_wire(encode(event)), line, detail), DecodeStatus::ok) << detail;
  EXPECT_EQ(line.event.message, "\\x1B[2Jamp\\xFF");
  Reply error;
  error.id = 3;
  error.error = ErrorCode::wrong_state;
  error.message =
      "\x07"
      "bell";
  ASSERT_EQ(decode_frame_line(through_the_wire(encode(error)), line, detail), DecodeStatus::ok) << detail;
  EXPECT_EQ(line.reply.message, "\\x07bell");
}

// A frame's ratings are what the host plans against: an IDENT whose capacity, stroke, speed or rates are not
// positive finite numbers is refused, naming the field.
TEST(WireMessages, AnIdentityWithRatingsThatAreNoneIsRefused) {
  const frame::FrameIdentity good{"pressrig", "sim frame", "SIM 0001", "1.0", 3e5, 0.1, 0.01, 1000, 1000};
  frame::FrameIdentity back;
  std::string detail;
  ASSERT_TRUE(identity_from_fields(identity_fields(good), back, detail)) << detail;
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, std::string>>{{"capacity", "nan"},
                                                        {"stroke", "-1"},
                                                        {"max_speed", "inf"},
                                                        {"servo_rate", "0"},
                                                        {"max_stream_rate", "-5"}}) {
    auto fields = identity_fields(good);
    fields[key] = value;
    EXPECT_FALSE(identity_from_fields(fields, back, detail)) << key;
    EXPECT_NE(detail.find("IDENT reply gives " + key + "="), std::string::npos) << detail;
  }
}

TEST(WireMessages, StrictDecoderRefusesWhatItDoesNotKnow) {
  Command command;
  FrameLine line;
  std::string detail;
  EXPECT_EQ(decode_command("", command, detail), DecodeStatus::empty);
  EXPECT_EQ(decode_command("1 FLY", command, detail), DecodeStatus::unknown_verb);
  EXPECT_EQ(decode_command("x PING", command, detail), DecodeStatus::bad_field);
  EXPECT_EQ(decode_command("1 PING extra=1", command, detail), DecodeStatus::bad_field);
  EXPECT_EQ(decode_command("1 CREDIT n=1 n=2", command, detail), DecodeStatus::bad_field);
  EXPECT_EQ(decode_command("1 QUEUE kind=ramp", command, detail), DecodeStatus::bad_field);
  EXPECT_EQ(decode_command("1 QUEUE kind=ramp mode=position tag=0 rate=1e999", command, detail),
            DecodeStatus::bad_field);
  EXPECT_EQ(decode_command("1 QUEUE kind=ramp mode=position tag=0 until=load=>3", command, detail),
            DecodeStatus::bad_field);
  EXPECT_EQ(decode_frame_line("X 1", line, detail), DecodeStatus::unknown_type);
  EXPECT_EQ(decode_frame_line("S 1 2 3", line, detail), DecodeStatus::missing_field);
  EXPECT_EQ(decode_frame_line("S -1 0 0 0 0 0 position 0", line, detail), DecodeStatus::bad_field);
  // an event's unreadable field is named ("an unreadable field" had left an unknown kind to be found)
  EXPECT_EQ(decode_frame_line("E frobnicated 1 0 - 0 nan -", line, detail), DecodeStatus::bad_field);
  EXPECT_EQ(detail, "event with an unreadable kind (not one this host knows)");
  EXPECT_EQ(decode_frame_line("E segment_done 1 x - 0 nan -", line, detail), DecodeStatus::bad_field);
  EXPECT_EQ(detail, "event with an unreadable tag");
  EXPECT_EQ(decode_frame_line("R 1 ERR 0 -", line, detail), DecodeStatus::bad_field);
  EXPECT_EQ(decode_frame_line("C", line, detail), DecodeStatus::bad_field);
  EXPECT_FALSE(detail.empty());
}

TEST(WireMessages, HelloResumeMustNameAClockMark) {
  Command command;
  std::string detail;
  ASSERT_EQ(decode_command("1 HELLO version=1 resume=0.2", command, detail), DecodeStatus::ok) << detail;
  EXPECT_EQ(command.resume_after, 0.2);
  for (const char* mark : {"nan", "-0.1", "inf"}) {
    EXPECT_EQ(decode_command(std::string("1 HELLO version=1 resume=") + mark, command, detail),
              DecodeStatus::bad_field)
        << mark;
    EXPECT_NE(detail.find("is not a clock mark"), std::string::npos) << detail;
  }
}

}  // namespace
}  // namespace pressrig::wire
