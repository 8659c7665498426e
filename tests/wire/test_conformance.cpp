// Wire protocol conformance of the simulated frame, run over TCP (127.0.0.1) and over a pty: framing, error
// codes, lifecycle, virtual clock on credit, sample sequence, events, limit actions, watchdog, e-stop.
#include <gtest/gtest.h>

#include "drivers/wire/wire_text.hpp"
#include "tests/wire/wire_test_support.hpp"

namespace pressrig::test {
namespace {

using wire::ErrorCode;
using wire::FrameLine;

class Conformance : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    sim::SessionOptions session;
    session.specimen_model = "elastic";
    listener_ = std::make_unique<ListenerThread>(GetParam(), session);
    ASSERT_TRUE(listener_->failure().empty()) << listener_->failure();
    ASSERT_FALSE(listener_->uri().empty());
    client_ = std::make_unique<RawClient>(listener_->connect());
    auto hello = client_->command("HELLO version=1");
    ASSERT_TRUE(hello && hello->ok());
  }

  void expect_ok(const std::string& body) {
    auto reply = client_->command(body);
    ASSERT_TRUE(reply) << body;
    EXPECT_TRUE(reply->ok()) << body << ": " << reply->message;
  }

  void expect_error(const std::string& body, ErrorCode code) {
    auto reply = client_->command(body);
    ASSERT_TRUE(reply) << body;
    EXPECT_EQ(reply->error, code) << body << ": " << reply->message;
  }

  void activate_with(const std::string& segment) {
    expect_ok("SPECIMEN height=0.0762 area=0.0020268 grain=0.000355");
    expect_ok("ACTIVATE");
    expect_ok("QUEUE " + segment);
    expect_ok("START");
  }

  // Reads stream lines until an event of `kind` or `limit` lines; returns it.
  std::optional<frame::FrameEvent> wait_for_event(frame::FrameEventKind kind, int limit = 20000) {
    for (int i = 0; i < limit; ++i) {
      auto line = client_->next();
      if (!line) return std::nullopt;
      if (line->type == FrameLine::Type::event && line->event.kind == kind) return line->event;
    }
    return std::nullopt;
  }

  std::unique_ptr<ListenerThread> listener_;
  std::unique_ptr<RawClient> client_;
};

TEST_P(Conformance, HelloNegotiatesVersionAndClock) {
  auto hello = client_->command("HELLO version=1");
  ASSERT_TRUE(hello);
  EXPECT_EQ(hello->fields["version"], "1");
  EXPECT_EQ(hello->fields["clock"], "virtual");
  EXPECT_EQ(hello->fields["slice"], "0.1");
  expect_error("HELLO version=2", ErrorCode::unsupported_version);
}

TEST_P(Conformance, IdentReportsCapabilities) {
  auto ident = client_->command("IDENT");
  ASSERT_TRUE(ident && ident->ok());
  frame::FrameIdentity identity;
  std::string detail;
  ASSERT_TRUE(wire::identity_from_fields(ident->fields, identity, detail)) << detail;
  EXPECT_EQ(identity.load_capacity, 300e3);
  EXPECT_EQ(identity.servo_rate, 1000.0);
  EXPECT_GT(identity.max_stream_rate, 0.0);
  EXPECT_EQ(ident->fields["modes"], "position,load,strain");
}

TEST_P(Conformance, CommandsOutOfStateOrMalformedGetTheirCodes) {
  expect_error("QUEUE kind=hold mode=position tag=0", ErrorCode::wrong_state);
  expect_error("START", ErrorCode::wrong_state);
  expect_error("LAUNCH", ErrorCode::unknown_verb);
  expect_error("QUEUE kind=hover mode=position tag=0", ErrorCode::bad_argument);
  expect_error("WATCHDOG timeout=-1", ErrorCode::bad_argument);
  expect_error("LIMIT id=1 channel=load upper=1e999 action=stop", ErrorCode::bad_argument);
  expect_ok("SPECIMEN height=0.0762 area=0.0020268");
  expect_ok("ACTIVATE");
  expect_error("ACTIVATE", ErrorCode::wrong_state);
  expect_error("LIMIT id=1 channel=load upper=1000 action=stop", ErrorCode::wrong_state);
  expect_error("SPECIMEN height=0.0762 area=0.0020268", ErrorCode::wrong_state);
  expect_error("QUEUE kind=hold mode=position sr=300 tag=0",
               ErrorCode::rejected);  // 300 Hz does not divide 1 kHz
}

TEST_P(Conformance, DamagedLinesAreReportedAndNeverActedOn) {
  expect_ok("SPECIMEN height=0.0762 area=0.0020268");
  std::string damaged = wire::seal("5 ACTIVATE");
  damaged[2] = 'B';
  client_->send_bytes(damaged);
  auto reply = client_->reply();
  ASSERT_TRUE(reply);
  EXPECT_FALSE(reply->id_known);
  EXPECT_EQ(reply->error, ErrorCode::malformed_line);
  client_->send_bytes("6 ACTIVATE\n");  // no checksum
  reply = client_->reply();
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->error, ErrorCode::malformed_line);
  client_->send_bytes(std::string("7 ACT\0IVATE", 11) + "*0000\n");
  reply = client_->reply();
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->error, ErrorCode::malformed_line);
  client_->send_bytes(std::string(5000, 'Z') + "\n");
  reply = client_->reply();
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->error, ErrorCode::line_too_long);
  // None of them activated the frame.
  expect_error("START", ErrorCode::wrong_state);
  expect_ok("ACTIVATE");
}

TEST_P(Conformance, VirtualClockRunsOnlyOnCreditOneSliceEach) {
  activate_with("kind=hold mode=position dur=5 sr=100 tag=4");
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  auto ping = client_->command("PING");
  ASSERT_TRUE(ping);
  EXPECT_EQ(ping->fields["t"], "0");  // no credit yet: the clock stands still
  client_->send("0 CREDIT n=2");
  std::uint64_t expected_sequence = 0;
  int clock_marks = 0;
  bool started = false;
  while (clock_marks < 2) {
    auto line = client_->next();
    ASSERT_TRUE(line) << "stream ended after " << expected_sequence << " samples";
    if (line->type == FrameLine::Type::sample) {
      EXPECT_EQ(line->sample.sequence, expected_sequence++);
      EXPECT_EQ(line->sample.tag, 4u);
      EXPECT_NEAR(line->sample.time, 0.01 * static_cast<double>(expected_sequence), 1e-9);
    } else if (line->type == FrameLine::Type::event) {
      started |= line->event.kind == frame::FrameEventKind::segment_started;
    } else if (line->type == FrameLine::Type::clock) {
      ++clock_marks;
      EXPECT_NEAR(line->clock, 0.1 * clock_marks, 1e-9);
    }
  }
  EXPECT_TRUE(started);
  EXPECT_EQ(expected_sequence, 20u);  // 2 slices of 0.1 s at 100 Hz
  ping = client_->command("PING");
  ASSERT_TRUE(ping);
  double frame_time = 0.0;
  ASSERT_TRUE(wire::parse_number(ping->fields["t"], frame_time));
  EXPECT_NEAR(frame_time, 0.2, 1e-9);
}

TEST_P(Conformance, SegmentDoneReportsWhyItEnded) {
  activate_with("kind=ramp mode=position rate=0.001 dur=nan until=position>=0.0001 sr=100 tag=2");
  client_->send("0 CREDIT n=20");
  auto done = wait_for_event(frame::FrameEventKind::segment_done);
  ASSERT_TRUE(done);
  EXPECT_EQ(done->segment_end, frame::SegmentEnd::condition);
  EXPECT_EQ(done->tag, 2u);
  EXPECT_GT(done->time, 0.09);
}

TEST_P(Conformance, LimitDetectorTripsWithItsId) {
  expect_ok("SPECIMEN height=0.0762 area=0.0020268");
  expect_ok("LIMIT id=3 channel=position upper=0.0002 action=stop");
  expect_ok("ACTIVATE");
  expect_ok("QUEUE kind=ramp mode=position rate=0.001 target=0.005 sr=100 tag=0");
  expect_ok("START");
  client_->send("0 CREDIT n=20");
  auto trip = wait_for_event(frame::FrameEventKind::limit_tripped);
  ASSERT_TRUE(trip);
  EXPECT_EQ(trip->limit_id, 3u);
  EXPECT_GE(trip->value, 0.0002);
}

TEST_P(Conformance, SilentHostTripsTheWatchdog) {
  expect_ok("WATCHDOG timeout=0.2");
  activate_with("kind=ramp mode=position rate=0.0001 target=0.001 sr=10 tag=0");
  auto watchdog = wait_for_event(frame::FrameEventKind::watchdog, 1000);
  ASSERT_TRUE(watchdog);
  EXPECT_NE(watchdog->message.find("holding"), std::string::npos) << watchdog->message;
}

TEST_P(Conformance, EstopRefusesCommandsUntilReset) {
  activate_with("kind=hold mode=position dur=5 tag=0");
  expect_ok("ESTOP");
  expect_error("QUEUE kind=hold mode=position tag=1", ErrorCode::estopped);
  expect_ok("RESET");
  expect_ok("QUEUE kind=hold mode=position dur=1 tag=1");
}

TEST_P(Conformance, ResumeReplaysTheStreamAfterTheGivenClockMark) {
  activate_with("kind=hold mode=position dur=5 sr=100 tag=0");
  client_->send("0 CREDIT n=2");
  int marks = 0;
  while (marks < 2) {
    auto line = client_->next();
    ASSERT_TRUE(line);
    marks += line->type == FrameLine::Type::clock;
  }
  expect_error("HELLO version=1 resume=0.05", ErrorCode::wrong_state);  // not a clock mark it sent
  expect_error("HELLO version=1 resume=nan", ErrorCode::bad_argument);  // not a time: no fresh start either
  auto resumed = client_->command("HELLO version=1 resume=0.1");
  ASSERT_TRUE(resumed && resumed->ok());
  EXPECT_EQ(resumed->fields["resumed"], "1");
  std::uint64_t expected_sequence = 10;  // the second slice again, from its first sample
  for (;;) {
    auto line = client_->next();
    ASSERT_TRUE(line);
    if (line->type == FrameLine::Type::clock) {
      EXPECT_NEAR(line->clock, 0.2, 1e-12);
      break;
    }
    if (line->type == FrameLine::Type::sample) {
      EXPECT_EQ(line->sample.sequence, expected_sequence++);
    }
  }
  EXPECT_EQ(expected_sequence, 20u);
  expect_ok("STOP");  // still the same active frame
}

INSTANTIATE_TEST_SUITE_P(OverTcpAndPty, Conformance, ::testing::Values("tcp", "pty"));

}  // namespace
}  // namespace pressrig::test
