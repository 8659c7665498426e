// WirePress on an in-memory link (a ByteTransport that hands bytes straight to a sim::FrameSession, with a
// hook to damage what comes back), and the press URI parser.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <system_error>
#include <thread>
#include <utility>

#include "drivers/wire/asio_transports.hpp"
#include "drivers/wire/line_framing.hpp"
#include "drivers/wire/wire_press.hpp"
#include "drivers/wire/wire_text.hpp"
#include "drivers/wire/wire_uri.hpp"
#include "protocol/load_protocol.hpp"
#include "sim/wire_server/frame_session.hpp"

namespace pressrig::wire {
namespace {

class LoopbackTransport : public ByteTransport {
 public:
  explicit LoopbackTransport(sim::SessionOptions options) : session_(std::move(options)) {}

  TransportStatus write(std::string_view bytes, std::chrono::milliseconds) override {
    if (closed_) return {TransportStatus::Code::closed, "loopback: closed"};
    written.append(bytes);
    session_.receive(bytes, now());
    return {};
  }
  TransportStatus read_some(std::string& received, std::chrono::milliseconds timeout) override {
    if (closed_) return {TransportStatus::Code::closed, "loopback: closed"};
    if (pause_next_read.count() > 0) {  // the host stopped while it waited, and its read timed out on waking
      std::this_thread::sleep_for(std::exchange(pause_next_read, std::chrono::milliseconds(0)));
      return {TransportStatus::Code::timeout, ""};
    }
    session_.step(now());
    std::string bytes = session_.take_output(now());
    if (damage) damage(bytes);
    if (session_.wants_close()) closed_ = true;
    if (bytes.empty()) {
      if (closed_) return {TransportStatus::Code::closed, "loopback: closed by the frame"};
      std::this_thread::sleep_for(std::min(timeout, std::chrono::milliseconds(1)));
      return {TransportStatus::Code::timeout, ""};
    }
    received += bytes;
    return {};
  }
  void close() override { closed_ = true; }
  std::string endpoint() const override { return "loopback"; }

  std::function<void(std::string&)> damage;
  std::chrono::milliseconds pause_next_read{0};
  std::string written;  // every byte the host sent

 private:
  static double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
  sim::FrameSession session_;
  bool closed_ = false;
};

struct Bench {
  LoopbackTransport* link = nullptr;
  std::unique_ptr<WirePress> press;

  explicit Bench(sim::SessionOptions options = {}, WireOptions wire = {},
                 const std::vector<frame::LimitDetector>& limits = {}) {
    options.specimen_model = "elastic";
    auto transport = std::make_unique<LoopbackTransport>(options);
    link = transport.get();
    press = std::make_unique<WirePress>(std::move(transport), wire);
    press->configure({0.0762, 2.027e-3, 0.0});
    EXPECT_TRUE(press->activate(limits).ok());
    frame::Segment hold;
    hold.kind = frame::SegmentKind::hold;
    hold.duration = 10.0;
    EXPECT_TRUE(press->queue(hold).ok());
    EXPECT_TRUE(press->start().ok());
  }

  // Polls until a failure or `polls` polls; returns every sample handed over.
  std::vector<frame::Sample> poll(int polls, PressStatus& status) {
    std::vector<frame::Sample> samples;
    for (int i = 0; i < polls; ++i) {
      PollResult result;
      press->poll(result, std::chrono::milliseconds(100));
      samples.insert(samples.end(), result.samples.begin(), result.samples.end());
      status = result.status;
      if (!status.ok()) break;
    }
    return samples;
  }
};

TEST(WirePress, IdentifiesTheFrameAndHandsOverOneSlicePerPoll) {
  Bench bench;
  EXPECT_TRUE(bench.press->virtual_clock());
  EXPECT_EQ(bench.press->identity().load_capacity, 300e3);
  EXPECT_NE(bench.press->description().find("loopback"), std::string::npos);
  PressStatus status;
  const auto samples = bench.poll(5, status);
  ASSERT_TRUE(status.ok()) << status.message;
  ASSERT_EQ(samples.size(), 50u);  // 5 slices of 0.1 s at 100 Hz
  for (std::size_t i = 0; i < samples.size(); ++i) EXPECT_EQ(samples[i].sequence, i);
}

TEST(WirePress, RefusedCommandIsRejectedNotAFailure) {
  Bench bench;
  frame::Segment bad;
  bad.stream_rate = 300.0;  // does not divide the servo rate
  const PressStatus refused = bench.press->queue(bad);
  EXPECT_EQ(refused.code, PressStatusCode::rejected);
  EXPECT_NE(refused.message.find("code 31"), std::string::npos) << refused.message;
  PressStatus status;
  bench.poll(2, status);
  EXPECT_TRUE(status.ok()) << status.message;
}

TEST(WirePress, DamagedSampleFailsThePressForGoodAfterHandingOverWhatCameBefore) {
  Bench bench;
  PressStatus status;
  ASSERT_EQ(bench.poll(3, status).size(), 30u);
  bench.link->damage = [](std::string& bytes) {
    const auto at = bytes.find("S 3");
    if (at != std::string::npos) bytes[at + 2] = '7';
  };
  const auto after = bench.poll(5, status);
  EXPECT_EQ(status.code, PressStatusCode::protocol_error);
  EXPECT_NE(status.message.find("checksum mismatch"), std::string::npos) << status.message;
  EXPECT_NE(status.message.find("frame time"), std::string::npos) << status.message;
  EXPECT_TRUE(after.empty());  // the damaged line was the first of the slice
  EXPECT_EQ(bench.press->start().code, PressStatusCode::protocol_error);  // sticky
}

// Whether the host sent a command line with `verb` after byte `from` of what it wrote.
bool sent_after(const LoopbackTransport& link, std::size_t from, const std::string& verb) {
  for (std::size_t at = link.written.find('\n', from);
       at != std::string::npos && at + 1 < link.written.size(); at = link.written.find('\n', at + 1)) {
    const std::size_t space = link.written.find(' ', at + 1);
    if (link.written.compare(space + 1, verb.size() + 1, verb + "*") == 0) return true;
  }
  return false;
}

TEST(WirePress, DeactivateAfterAProtocolErrorReportsItsOwnResult) {
  // It returned the stored failure, and the engine filed "press: deactivate failed: <that failure>" for a
  // DEACTIVATE the frame had answered OK.
  Bench bench;
  PressStatus status;
  ASSERT_EQ(bench.poll(3, status).size(), 30u);
  bench.link->damage = [](std::string& bytes) {  // every slice's first sample 3x damaged from now on
    const auto at = bytes.find("S 3");
    if (at != std::string::npos) bytes[at + 2] = '7';
  };
  bench.poll(5, status);
  ASSERT_EQ(status.code, PressStatusCode::protocol_error);
  const std::size_t before = bench.link->written.size() - 1;
  const PressStatus deactivated = bench.press->deactivate();
  EXPECT_TRUE(deactivated.ok()) << deactivated.message;
  EXPECT_TRUE(sent_after(*bench.link, before, "DEACTIVATE"));
}

TEST(WirePress, StopAndEstopAreStillSentAfterAProtocolError) {
  // Garbage, a CRC mismatch, a gap: the link still works, and until 2026-12-25 the frame was never told to
  // stop (the engine's STOP returned the stored failure unsent).
  Bench bench;
  PressStatus status;
  ASSERT_EQ(bench.poll(3, status).size(), 30u);
  bench.link->damage = [](std::string& bytes) { bytes = "garbage\n" + bytes; };
  bench.poll(5, status);
  ASSERT_EQ(status.code, PressStatusCode::protocol_error);
  using Call = PressStatus (WirePress::*)();
  for (const auto& [verb, call] :
       {std::pair<std::string, Call>{"STOP", &WirePress::stop}, {"ESTOP", &WirePress::estop}}) {
    const std::size_t before = bench.link->written.size() - 1;
    const PressStatus sent = (bench.press.get()->*call)();
    EXPECT_TRUE(sent.ok()) << verb << ": " << sent.message;
    EXPECT_TRUE(sent_after(*bench.link, before, verb)) << verb;
  }
  EXPECT_EQ(bench.press->start().code, PressStatusCode::protocol_error) << "the failure is still sticky";
}

// Lines a misbehaving frame adds after what the session sent, each sealed with a good checksum.
std::function<void(std::string&)> append_once(std::string body) {
  auto pending = std::make_shared<bool>(true);
  return [pending, line = seal(body)](std::string& bytes) {
    if (*pending && !bytes.empty()) {
      bytes += line;
      *pending = false;
    }
  };
}

TEST(WirePress, ClockMarkThatIsNotATimeOrRunsBackwardsFailsThePress) {
  for (const char* mark : {"C nan", "C -1", "C 0.05"}) {
    Bench bench;
    PressStatus status;
    ASSERT_EQ(bench.poll(2, status).size(), 20u) << mark;  // marks at 0.1 and 0.2 s
    bench.link->damage = append_once(mark);
    bench.poll(5, status);
    EXPECT_EQ(status.code, PressStatusCode::protocol_error) << mark;
    EXPECT_NE(status.message.find("does not run backwards"), std::string::npos) << status.message;
  }
}

TEST(WirePress, ReplyToACommandNeverSentFailsThePress) {
  Bench bench;
  PressStatus status;
  ASSERT_TRUE(bench.poll(2, status).size() == 20u && status.ok()) << status.message;
  bench.link->damage = append_once("R 99999 OK");
  bench.poll(5, status);
  EXPECT_EQ(status.code, PressStatusCode::protocol_error);
  EXPECT_NE(status.message.find("a reply to command 99999"), std::string::npos) << status.message;
  EXPECT_NE(status.message.find("never sent"), std::string::npos) << status.message;
}

TEST(WirePress, SequenceGapIsDetectedAndSaysHowManyWereLost) {
  sim::SessionOptions options;
  options.faults.gap_at = 0.25;
  Bench bench(options);
  PressStatus status;
  const auto samples = bench.poll(10, status);
  EXPECT_EQ(status.code, PressStatusCode::protocol_error);
  EXPECT_NE(status.message.find("sequence gap"), std::string::npos) << status.message;
  EXPECT_NE(status.message.find("(1 lost)"), std::string::npos) << status.message;
  ASSERT_FALSE(samples.empty());
  EXPECT_LE(samples.back().time, 0.3);
}

// A sample sent twice is not a gap of "0 lost": it is said to have come again.
TEST(WirePress, ASampleSentAgainIsOutOfOrderNotAGap) {
  Bench bench;
  PressStatus status;
  ASSERT_EQ(bench.poll(2, status).size(), 20u);
  auto pending = std::make_shared<bool>(true);
  bench.link->damage = [pending](std::string& bytes) {
    const auto at = bytes.starts_with("S ") ? 0 : bytes.find("\nS ");
    if (!*pending || at == std::string::npos) return;
    const auto start = at == 0 ? 0 : at + 1, end = bytes.find('\n', start) + 1;
    bytes.insert(end, bytes.substr(start, end - start));  // the same sample line once more
    *pending = false;
  };
  bench.poll(5, status);
  EXPECT_EQ(status.code, PressStatusCode::protocol_error);
  EXPECT_NE(status.message.find("sequence out of order"), std::string::npos) << status.message;
  EXPECT_NE(status.message.find("again or late"), std::string::npos) << status.message;
}

// Rewrites the time field of sample `sequence` in `bytes` (whole sealed lines) to `time`, sealed again.
void restamp_sample(std::string& bytes, const std::string& sequence, const std::string& time) {
  std::string out;
  for (std::size_t at = 0; at < bytes.size();) {
    const std::size_t end = std::min(bytes.find('\n', at), bytes.size() - 1) + 1;
    std::string line = bytes.substr(at, end - at);
    std::string_view body;
    if (line.starts_with("S " + sequence + " ") && line.ends_with('\n') &&
        unseal(std::string_view(line).substr(0, line.size() - 1), body) == LineStatus::ok) {
      std::string fields(body);
      const std::size_t t_begin = fields.find(' ', 2) + 1, t_end = fields.find(' ', t_begin);
      line = seal(fields.substr(0, t_begin) + time + fields.substr(t_end));
    }
    out += line;
    at = end;
  }
  bytes = out;
}

TEST(WirePress, ASampleStampedAfterTheMarkThatClosesItsSliceIsNamed) {
  // Sample 25 stamped 1e300 s, in a slice the mark closes at 0.3 s: the jump is that sample's, not the
  // next's.
  Bench bench;
  bench.link->damage = [](std::string& bytes) { restamp_sample(bytes, "25", "1e300"); };
  PressStatus status;
  const auto samples = bench.poll(10, status);
  EXPECT_EQ(status.code, PressStatusCode::protocol_error);
  EXPECT_NE(status.message.find("sample 25 at frame time 1e+300 s is stamped after the clock mark at 0.3 s "
                                "that closes its slice"),
            std::string::npos)
      << status.message;
  // The slices before it and what came before it in its own; until 2026-12-25 it and the rest of its slice
  // were handed over too, and the engine kept it as data.
  ASSERT_EQ(samples.size(), 25u);
  EXPECT_EQ(samples.back().sequence, 24u);
}

// Inserts `body`, sealed, after the line of sample `sequence` (once).
std::function<void(std::string&)> insert_after_sample(std::string sequence, std::string body) {
  auto pending = std::make_shared<bool>(true);
  return [pending, sequence, line = seal(body)](std::string& bytes) {
    const std::string head = "S " + sequence + " ";
    const auto at = bytes.starts_with(head) ? 0 : bytes.find("\n" + head);
    if (!*pending || at == std::string::npos) return;
    bytes.insert(bytes.find('\n', at + 1) + 1, line);
    *pending = false;
  };
}

TEST(WirePress, AnEventStampedAfterTheMarkThatClosesItsSliceIsNotHandedOver) {
  // A segment_done at 5 s in the slice the mark closes at 0.3 s: handed over, it ended the run "completed".
  Bench bench;
  bench.link->damage = insert_after_sample("25", "E segment_done 5 0 duration 0 nan -");
  std::vector<frame::Sample> samples;
  std::vector<frame::FrameEvent> events;
  PressStatus status;
  for (int i = 0; i < 10 && status.ok(); ++i) {
    PollResult result;
    bench.press->poll(result, std::chrono::milliseconds(100));
    samples.insert(samples.end(), result.samples.begin(), result.samples.end());
    events.insert(events.end(), result.events.begin(), result.events.end());
    status = result.status;
  }
  EXPECT_EQ(status.code, PressStatusCode::protocol_error);
  EXPECT_NE(
      status.message.find("event segment_done at frame time 5 s is stamped after the clock mark at 0.3 s"),
      std::string::npos)
      << status.message;
  ASSERT_EQ(samples.size(), 26u) << "what came before the event, and nothing after it";
  EXPECT_EQ(samples.back().sequence, 25u);
  for (const frame::FrameEvent& event : events) EXPECT_NE(event.kind, frame::FrameEventKind::segment_done);
}

// Polls until a failure or 10 polls, gathering what is handed over.
struct Gathered {
  std::vector<frame::Sample> samples;
  std::vector<frame::FrameEvent> events;
  PressStatus status;
};
Gathered poll_gathering(Bench& bench) {
  Gathered gathered;
  for (int i = 0; i < 10 && gathered.status.ok(); ++i) {
    PollResult result;
    bench.press->poll(result, std::chrono::milliseconds(100));
    gathered.samples.insert(gathered.samples.end(), result.samples.begin(), result.samples.end());
    gathered.events.insert(gathered.events.end(), result.events.begin(), result.events.end());
    gathered.status = result.status;
  }
  return gathered;
}

TEST(WirePress, AnEventThatIsNoTimeOrEarlierThanWhatCameBeforeIsRefused) {
  // Sample 25 is stamped 0.26 s. A segment_done at nan made the run's last stage end nan (and the samples
  // after the real end were kept); one stamped earlier than what came before it was acted on out of order.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"E segment_done nan 0 duration 0 nan -", "is stamped nan s, not a finite frame time"},
      {"E segment_done inf 0 duration 0 nan -", "is stamped inf s, not a finite frame time"},
      {"E queue_empty 0.1 0 stopped 0 nan -",
       "is stamped 0.1 s, before the clock mark at 0.2 s that closed the slices before it"}};
  for (const auto& [event, expected] : cases) {
    Bench bench;
    bench.link->damage = insert_after_sample("25", event);
    const Gathered gathered = poll_gathering(bench);
    EXPECT_EQ(gathered.status.code, PressStatusCode::protocol_error) << event;
    EXPECT_NE(gathered.status.message.find(expected + ": \"" + event + "*"), std::string::npos)
        << gathered.status.message;
    EXPECT_EQ(gathered.samples.size(), 26u) << event;
    for (const frame::FrameEvent& handed : gathered.events)
      EXPECT_EQ(handed.kind, frame::FrameEventKind::segment_started) << event;
  }
}

// Within a slice the lines may come in any order: a segment's first samples before its segment_started
// (stamped at the tick the segment began) are the frame's right, and the engine orders each poll by time.
TEST(WirePress, AnEventEarlierThanSamplesOfItsOwnSliceIsTaken) {
  Bench bench;
  bench.link->damage = insert_after_sample("25", "E queue_empty 0.21 0 stopped 0 nan -");  // slice 0.2 .. 0.3
  const Gathered gathered = poll_gathering(bench);
  EXPECT_TRUE(gathered.status.ok()) << gathered.status.message;
  EXPECT_TRUE(std::any_of(gathered.events.begin(), gathered.events.end(), [](const frame::FrameEvent& event) {
    return event.kind == frame::FrameEventKind::queue_empty && event.time == 0.21;
  }));
}

// ... and they are handed over in time order: the engine merges them with the samples assuming each list is
// (a trip at 0.28 s sent before a stage's end at 0.22 s would have been acted on first).
TEST(WirePress, ASlicesEventsAreHandedOverInTimeOrder) {
  Bench bench;
  auto later = insert_after_sample("22", "E queue_empty 0.28 0 stopped 0 nan -");
  auto earlier = insert_after_sample("25", "E queue_empty 0.22 0 stopped 0 nan -");
  bench.link->damage = [=](std::string& bytes) {
    later(bytes);
    earlier(bytes);
  };
  const Gathered gathered = poll_gathering(bench);
  EXPECT_TRUE(gathered.status.ok()) << gathered.status.message;
  std::vector<double> times;
  for (const frame::FrameEvent& event : gathered.events)
    if (event.kind == frame::FrameEventKind::queue_empty) times.push_back(event.time);
  EXPECT_EQ(times, (std::vector<double>{0.22, 0.28}));
  EXPECT_TRUE(
      std::is_sorted(gathered.events.begin(), gathered.events.end(),
                     [](const frame::FrameEvent& a, const frame::FrameEvent& b) { return a.time < b.time; }));
}

// A frame's own detectors (its overload and stroke protection) trip under ids the host never staged: the trip
// is handed over like any other, so that the engine unloads the specimen through its safe ending.
TEST(WirePress, ALimitTripOfTheFramesOwnDetectorIsHandedOver) {
  frame::LimitDetector load;
  load.id = 3;
  load.channel = frame::Channel::load;
  load.upper = 1e6;
  for (const std::uint32_t id : {3u, 7u}) {
    Bench bench({}, {}, {load});
    bench.link->damage =
        insert_after_sample("25", "E limit_tripped 0.26 0 stopped " + std::to_string(id) + " 1 -");
    const Gathered gathered = poll_gathering(bench);
    EXPECT_TRUE(gathered.status.ok()) << gathered.status.message;
    EXPECT_TRUE(std::any_of(gathered.events.begin(), gathered.events.end(),
                            [&](const frame::FrameEvent& event) {
                              return event.kind == frame::FrameEventKind::limit_tripped &&
                                     event.limit_id == id;
                            }))
        << id;
  }
}

TEST(WirePress, ASecondReplyToACommandFailsThePress) {
  // A frame that answers START with OK and then with an ERR: the ERR was dropped, and the run went on.
  Bench bench;
  bench.link->damage = [](std::string& bytes) {
    if (bytes.starts_with("R ") && bytes.find(" OK") != std::string::npos) {
      const std::string id = bytes.substr(2, bytes.find(' ', 2) - 2);
      bytes += seal("R " + id + " ERR 50 late");
    }
  };
  PressStatus status;
  bench.press->hold();  // answered OK, then ERR
  bench.poll(3, status);
  EXPECT_EQ(status.code, PressStatusCode::protocol_error);
  EXPECT_NE(status.message.find("a second reply to command "), std::string::npos) << status.message;
  EXPECT_NE(status.message.find("(ERR 50 late): every command gets one"), std::string::npos)
      << status.message;
}

// The press's status after three polls of a good stream, then three with `damage` done to what the frame
// sends.
PressStatus status_once_damaged(std::function<void(std::string&)> damage) {
  Bench bench;
  PressStatus status;
  EXPECT_EQ(bench.poll(3, status).size(), 30u);
  bench.link->damage = std::move(damage);
  bench.poll(3, status);
  return status;
}

TEST(WirePress, ARefusedCreditIsNamedAsSuch) {
  // CREDIT and HB go out with id 0 and are answered only when refused: such an answer is no second reply.
  const PressStatus status = status_once_damaged(
      [](std::string& bytes) { bytes += seal("R 0 ERR 20 no%20credit%20while%20holding"); });
  EXPECT_EQ(status.code, PressStatusCode::protocol_error);
  EXPECT_NE(status.message.find("the frame refused a CREDIT or HB at frame time"), std::string::npos)
      << status.message;
  EXPECT_NE(status.message.find("(ERR 20 no credit while holding)"), std::string::npos) << status.message;
}

TEST(WirePress, AnOkWithIdZeroIsAnUnexpectedReplyNotARefusal) {
  // It was reported as "the frame refused a CREDIT or HB ... (ERR 0 )".
  const PressStatus status = status_once_damaged(append_once("R 0 OK"));
  EXPECT_EQ(status.code, PressStatusCode::protocol_error);
  EXPECT_NE(status.message.find("an unexpected reply R 0 OK at frame time 0.4 s: CREDIT and HB (id 0) are "
                                "answered only when refused"),
            std::string::npos)
      << status.message;
  EXPECT_EQ(status.message.find("refused a CREDIT"), std::string::npos) << status.message;
}

TEST(WirePress, AFramesTextIsEscapedOnceInTheFailure) {
  // Decoding makes a message printable; the driver did so once more, and "\xFF" was shown "\x5CxFF".
  const PressStatus status = status_once_damaged(append_once("R 0 ERR 30 no%FF%1B"));
  EXPECT_EQ(status.code, PressStatusCode::protocol_error);
  EXPECT_NE(status.message.find("(ERR 30 no\\xFF\\x1B)"), std::string::npos) << status.message;
  EXPECT_EQ(status.message.find("\\x5C"), std::string::npos) << status.message;
}

// A frame of another protocol version, or one that does not say, is refused before anything is sent to it.
TEST(WirePress, AHelloOfAnotherProtocolVersionIsRefused) {
  for (const std::string& reply_fields :
       {std::string("clock=virtual slice=0.1 version=2"), std::string("clock=virtual slice=0.1")}) {
    sim::SessionOptions options;
    options.specimen_model = "elastic";
    auto transport = std::make_unique<LoopbackTransport>(options);
    transport->damage = [&](std::string& bytes) {
      if (bytes.starts_with("R ") && bytes.find("clock=virtual") != std::string::npos)
        bytes = seal("R " + bytes.substr(2, bytes.find(' ', 2) - 2) + " OK " + reply_fields);
    };
    WirePress press(std::move(transport), {});
    try {
      press.configure({0.0762, 2.027e-3, 0.0});
      ADD_FAILURE() << "a HELLO answered " << reply_fields << " was taken";
    } catch (const PressError& e) {
      const std::string expected = reply_fields.ends_with("version=2") ? "HELLO reply gives version=2;"
                                                                       : "HELLO reply gives version=(none);";
      EXPECT_NE(std::string(e.what()).find(expected + " this host speaks version 1"), std::string::npos)
          << e.what();
    }
  }
}

// The clock a frame names decides how the host paces it (credit or heartbeats): one it does not know is a
// configuration error, not a real-time clock by default.
TEST(WirePress, AHelloWithAClockItDoesNotKnowIsRefused) {
  sim::SessionOptions options;
  options.specimen_model = "elastic";
  auto transport = std::make_unique<LoopbackTransport>(options);
  transport->damage = [](std::string& bytes) {
    if (bytes.starts_with("R ") && bytes.find("clock=virtual") != std::string::npos)
      bytes = seal("R " + bytes.substr(2, bytes.find(' ', 2) - 2) + " OK clock=weird slice=0.1 version=1");
  };
  WirePress press(std::move(transport), {});
  try {
    press.configure({0.0762, 2.027e-3, 0.0});
    ADD_FAILURE() << "a HELLO with clock=weird was taken";
  } catch (const PressError& e) {
    EXPECT_NE(std::string(e.what()).find("HELLO reply gives clock=weird, neither virtual nor real"),
              std::string::npos)
        << e.what();
  }
}

// Marks are judged against 0.1 s slices: a frame that says its slices are 2 s long was failed a second into
// the run for closing none; it is refused at the handshake.
TEST(WirePress, AHelloWithSlicesLongerThanATenthOfASecondIsRefused) {
  for (const std::string slice : {"2", "0.2", "0", "nan"}) {
    sim::SessionOptions options;
    options.specimen_model = "elastic";
    auto transport = std::make_unique<LoopbackTransport>(options);
    transport->damage = [slice](std::string& bytes) {
      if (bytes.starts_with("R ") && bytes.find("clock=virtual") != std::string::npos)
        bytes = seal("R " + bytes.substr(2, bytes.find(' ', 2) - 2) + " OK clock=virtual slice=" + slice +
                     " version=1");
    };
    WirePress press(std::move(transport), {});
    try {
      press.configure({0.0762, 2.027e-3, 0.0});
      ADD_FAILURE() << "a HELLO with slice=" << slice << " was taken";
    } catch (const PressError& e) {
      EXPECT_NE(std::string(e.what()).find("HELLO reply gives slice=" + slice +
                                           "; this host needs a clock mark at least every 0.1 s"),
                std::string::npos)
          << e.what();
    }
  }
}

// A closed link is link_lost; a DEACTIVATE after it is not sent, and says so (it returned the earlier
// failure, which the engine filed as a false "deactivate failed").
TEST(WirePress, ClosedLinkIsLinkLost) {
  sim::SessionOptions options;
  options.faults.drop_at = 0.3;
  Bench bench(options);
  PressStatus status;
  bench.poll(20, status);
  ASSERT_EQ(status.code, PressStatusCode::link_lost);
  EXPECT_NE(status.message.find("link lost at frame time"), std::string::npos) << status.message;
  const PressStatus deactivated = bench.press->deactivate();
  EXPECT_EQ(deactivated.code, PressStatusCode::link_lost);
  EXPECT_EQ(deactivated.message, "loopback: DEACTIVATE not sent: the link to the frame is lost");
}

TEST(WirePress, SilentStreamIsLinkLostAfterTheStallTimeout) {
  sim::SessionOptions options;
  options.faults.stall_at = 0.2;
  WireOptions wire;
  wire.stream_timeout = std::chrono::milliseconds(300);
  Bench bench(options, wire);
  PressStatus status;
  const auto started = std::chrono::steady_clock::now();
  bench.poll(100, status);
  EXPECT_EQ(status.code, PressStatusCode::link_lost);
  EXPECT_NE(status.message.find("stream stalled"), std::string::npos) << status.message;
  EXPECT_GE(std::chrono::steady_clock::now() - started, std::chrono::milliseconds(300));
  // Silence is not a closed link: a frame whose stream stopped may still hear the host (this one does, and
  // answers), and one that is not told goes on moving.
  const std::size_t sent_before = bench.link->written.size();
  const PressStatus deactivated = bench.press->deactivate();
  EXPECT_TRUE(deactivated.ok()) << deactivated.message;
  EXPECT_NE(bench.link->written.find("DEACTIVATE", sent_before), std::string::npos) << bench.link->written;
}

// Every line that begins with `kind` ("R " a reply, "C " a clock mark) left out of what the frame sends.
void drop_lines(std::string& bytes, std::string_view kind) {
  std::string kept;
  for (std::size_t at = 0; at < bytes.size();) {
    const std::size_t end = std::min(bytes.find('\n', at), bytes.size() - 1) + 1;
    if (bytes.compare(at, kind.size(), kind) != 0) kept.append(bytes, at, end - at);
    at = end;
  }
  bytes = kept;
}

void drop_replies(std::string& bytes) {
  drop_lines(bytes, "R ");
}

// An ACTIVATE whose reply never came may have been obeyed: the DEACTIVATE after the failed activation is
// sent (it was not, and a frame paused across its ACTIVATE was left active, streaming, its limits armed).
TEST(WirePress, AnActivateThatGotNoReplyIsFollowedByADeactivate) {
  sim::SessionOptions options;
  options.specimen_model = "elastic";
  auto transport = std::make_unique<LoopbackTransport>(options);
  LoopbackTransport* link = transport.get();
  WireOptions wire;
  wire.io_timeout = std::chrono::milliseconds(200);
  WirePress press(std::move(transport), wire);
  press.configure({0.0762, 2.027e-3, 0.0});
  link->damage = [link](std::string& bytes) {  // from the ACTIVATE on, every reply lost
    if (link->written.find("ACTIVATE") != std::string::npos) drop_replies(bytes);
  };
  const PressStatus activated = press.activate({});
  EXPECT_NE(activated.message.find("no reply to ACTIVATE"), std::string::npos) << activated.message;
  EXPECT_EQ(activated.code, PressStatusCode::link_lost) << activated.message;
  const std::size_t sent_before = link->written.size();
  press.deactivate();
  EXPECT_NE(link->written.find("DEACTIVATE", sent_before), std::string::npos) << link->written;
}

// A frame that never answers the HELLO is named once in the failure ("press loopback: HELLO: loopback: no
// reply ..." said it twice).
TEST(WirePress, AConfigureThatFailsNamesTheEndpointOnce) {
  sim::SessionOptions options;
  auto transport = std::make_unique<LoopbackTransport>(options);
  transport->damage = drop_replies;
  WireOptions wire;
  wire.io_timeout = std::chrono::milliseconds(100);
  WirePress press(std::move(transport), wire);
  try {
    press.configure({0.0762, 2.027e-3, 0.0});
    ADD_FAILURE() << "configured without a reply";
  } catch (const PressError& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.rfind("press loopback: HELLO: no reply to HELLO", 0), 0u) << message;
    EXPECT_EQ(message.find("loopback", message.find("loopback") + 1), std::string::npos) << message;
  }
}

// A DEACTIVATE that fails is said to fail while deactivating, not "before activation".
TEST(WirePress, AFailedDeactivateSaysItWasDeactivating) {
  WireOptions wire;
  wire.io_timeout = std::chrono::milliseconds(100);
  Bench bench({}, wire);
  PressStatus status;
  bench.poll(3, status);
  ASSERT_TRUE(status.ok()) << status.message;
  bench.link->damage = drop_replies;
  const PressStatus deactivated = bench.press->deactivate();
  EXPECT_NE(deactivated.message.find("no reply to DEACTIVATE"), std::string::npos) << deactivated.message;
  EXPECT_NE(deactivated.message.find("while deactivating, after frame time 0.3 s"), std::string::npos)
      << deactivated.message;
  EXPECT_EQ(deactivated.message.find("before activation"), std::string::npos) << deactivated.message;
}

// A frame that stops answering (its replies lost on the way back) is a lost link, but one that may still
// carry commands: the STOP that timed out is sent again, and the DEACTIVATE, each waiting once for its reply.
TEST(WirePress, AFrameThatStopsAnsweringIsStillSentTheHaltsAndTheDeactivate) {
  WireOptions wire;
  wire.io_timeout = std::chrono::milliseconds(200);
  Bench bench({}, wire);
  PressStatus status;
  ASSERT_EQ(bench.poll(2, status).size(), 20u);
  bench.link->damage = drop_replies;
  const PressStatus stopped = bench.press->stop();
  EXPECT_EQ(stopped.code, PressStatusCode::link_lost);
  EXPECT_NE(stopped.message.find("no reply to STOP within 0.2 s"), std::string::npos) << stopped.message;
  const std::size_t sent_before = bench.link->written.size();
  const PressStatus estopped = bench.press->estop();
  EXPECT_EQ(estopped.message, "loopback: no reply to ESTOP after the failure within 0.2 s");
  const PressStatus deactivated = bench.press->deactivate();
  EXPECT_EQ(deactivated.code, PressStatusCode::link_lost);
  EXPECT_EQ(deactivated.message, "loopback: no reply to DEACTIVATE after the failure within 0.2 s");
  const std::string after = bench.link->written.substr(sent_before);
  EXPECT_NE(after.find("ESTOP"), std::string::npos) << after;
  EXPECT_NE(after.find("DEACTIVATE"), std::string::npos) << after;
}

TEST(WirePress, AHostPausedPastTheStallTimeoutReadsWhatTheFrameSentBeforeCallingItAStall) {
  // A suspended laptop or a stopped process: the frame's answer lies in the link, unread, when the host
  // wakes.
  WireOptions wire;
  wire.stream_timeout = std::chrono::milliseconds(300);
  Bench bench({}, wire);
  PressStatus status;
  ASSERT_EQ(bench.poll(3, status).size(), 30u);
  bench.link->pause_next_read = std::chrono::milliseconds(450);
  const auto after = bench.poll(3, status);
  EXPECT_TRUE(status.ok()) << status.message;
  ASSERT_EQ(after.size(), 30u);
  EXPECT_EQ(after.front().sequence, 30u);
}

TEST(WirePress, SamplesThatNoClockMarkClosesAreAStallAndAreHandedOverWithIt) {
  // A frame on its own clock (real time) that goes on streaming samples but stops closing its slices; within
  // the stall timeout it streams much less than the second of frame time the next test's refusal needs.
  sim::SessionOptions options;
  options.speed = 1.0;
  WireOptions wire;
  wire.stream_timeout = std::chrono::milliseconds(300);
  Bench bench(options, wire);
  PressStatus status;
  const std::size_t before = bench.poll(3, status).size();
  ASSERT_TRUE(status.ok()) << status.message;
  bench.link->damage = [](std::string& bytes) { drop_lines(bytes, "C "); };  // every clock mark left out
  const auto after = bench.poll(100, status);
  EXPECT_EQ(status.code, PressStatusCode::protocol_error)
      << "the link works: it still carries the DEACTIVATE";
  EXPECT_NE(status.message.find("stream stalled: no clock mark for"), std::string::npos) << status.message;
  EXPECT_NE(status.message.find("though samples still arrive"), std::string::npos) << status.message;
  // what arrived after the last mark is kept: about 0.3 s of host time at 1x and 100 Hz
  EXPECT_GT(after.size(), 15u);
  ASSERT_FALSE(after.empty());
  EXPECT_EQ(after.front().sequence, before);
}

// Samples held for a mark were kept until the stall timeout in host time, however many: a fast frame that
// closed no slice piled up 877 116 of them (197 MB) in 30 s. A second of frame time past the last mark (ten
// times the 0.1 s a frame promises) ends it, the samples kept, the link still carrying the DEACTIVATE.
TEST(WirePress, SamplesASecondOfFrameTimePastTheLastMarkEndTheRunBeforeTheStallTimeout) {
  sim::SessionOptions options;
  options.speed = 10.0;
  WireOptions wire;
  wire.stream_timeout = std::chrono::milliseconds(60000);
  Bench bench(options, wire);
  PressStatus status;
  const std::size_t before = bench.poll(3, status).size();
  ASSERT_TRUE(status.ok()) << status.message;
  bench.link->damage = [](std::string& bytes) { drop_lines(bytes, "C "); };
  const auto after = bench.poll(1000, status);
  EXPECT_EQ(status.code, PressStatusCode::protocol_error) << status.message;
  EXPECT_NE(status.message.find("no clock mark since the one at frame time"), std::string::npos)
      << status.message;
  EXPECT_NE(status.message.find("at least every 0.1 s"), std::string::npos) << status.message;
  // what came in the second after the last mark (100 Hz) and the ten samples let past it, not the one after
  ASSERT_FALSE(after.empty());
  EXPECT_EQ(after.front().sequence, before);
  EXPECT_GE(after.size(), 105u);
  EXPECT_LE(after.size(), 110u);
  EXPECT_LE(after.back().time, after.front().time + 1.11);
  const std::size_t sent_before = bench.link->written.size();
  EXPECT_TRUE(bench.press->deactivate().ok());
  EXPECT_NE(bench.link->written.find("DEACTIVATE", sent_before), std::string::npos);
}

// Bytes with no LF, however many, are one over-long line, and a protocol error as soon as they are more than
// a line can hold: they had read as silence, and the run waited out the stall timeout as for a lost link.
TEST(WirePress, BytesWithNoLineEndAreAnOverlongLineAtOnceNotASilentLink) {
  WireOptions wire;
  wire.stream_timeout = std::chrono::milliseconds(60000);
  Bench bench({}, wire);
  PressStatus status;
  ASSERT_EQ(bench.poll(3, status).size(), 30u);
  bench.link->damage = [](std::string& bytes) { bytes.assign(600, 'B'); };
  bench.poll(1000, status);
  EXPECT_EQ(status.code, PressStatusCode::protocol_error) << status.message;
  EXPECT_NE(status.message.find("longer than 1024 bytes"), std::string::npos) << status.message;
}

// The frame drops the link at 0.3 s of frame time, and the press tries `reconnect` for `within` to resume.
Bench dropped_and_resuming(std::chrono::milliseconds within,
                           std::function<std::unique_ptr<ByteTransport>()> reconnect) {
  sim::SessionOptions options;
  options.faults.drop_at = 0.3;
  WireOptions wire;
  wire.resume_within = within;
  wire.reconnect = std::move(reconnect);
  return Bench(options, wire);
}

TEST(WirePress, AResumeGivesUpAtOnceWhenTheOperatorAborts) {
  // Ctrl-C during a 20 s resume window: the run must not sit out the window deaf to the operator.
  int attempts = 0;
  std::atomic<bool> abort_requested{false};
  Bench bench =
      dropped_and_resuming(std::chrono::milliseconds(20000), [&]() -> std::unique_ptr<ByteTransport> {
        if (++attempts == 3) abort_requested = true;  // Ctrl-C while the press waits for its frame
        throw TransportError("loopback: nobody there");
      });
  bench.press->watch_abort(&abort_requested);
  PressStatus status;
  bench.poll(20, status);
  EXPECT_EQ(status.code, PressStatusCode::link_lost);
  EXPECT_NE(status.message.find("; could not resume: interrupted by the operator"), std::string::npos)
      << status.message;
  EXPECT_EQ(attempts, 3);
}

TEST(WirePress, ResumeThatCannotReconnectSaysSoAndFails) {
  int attempts = 0;
  Bench bench = dropped_and_resuming(std::chrono::milliseconds(200), [&]() -> std::unique_ptr<ByteTransport> {
    ++attempts;
    throw TransportError("loopback: nobody there");
  });
  PressStatus status;
  bench.poll(20, status);
  EXPECT_EQ(status.code, PressStatusCode::link_lost);
  EXPECT_NE(status.message.find("could not resume within 0.2 s (nobody there)"), std::string::npos)
      << status.message;
  EXPECT_GT(attempts, 1);
  EXPECT_EQ(bench.press->resumes(), 0u);
}

TEST(WirePress, AReconnectThatFailsOtherwiseThanByTheLinkIsOneMoreFailedTry) {
  // The system out of descriptors, say: the press fails as link lost, and poll() does not throw into the run
  // engine's loop (whose safe ending would then be skipped).
  int attempts = 0;
  Bench bench = dropped_and_resuming(std::chrono::milliseconds(200), [&]() -> std::unique_ptr<ByteTransport> {
    ++attempts;
    throw std::system_error(std::make_error_code(std::errc::too_many_files_open), "io_context");
  });
  PressStatus status;
  EXPECT_NO_THROW(bench.poll(20, status));
  EXPECT_EQ(status.code, PressStatusCode::link_lost);
  EXPECT_NE(status.message.find("could not resume within 0.2 s (io_context: "), std::string::npos)
      << status.message;
  EXPECT_GT(attempts, 1);
}

// The frame restarted while the link was down: the new one is not active, and answers the resume so.
std::unique_ptr<ByteTransport> restarted_frame() {
  sim::SessionOptions options;
  options.specimen_model = "elastic";
  return std::make_unique<LoopbackTransport>(options);
}

TEST(WirePress, ResumeTheFrameRefusesFailsAtOnceSayingWhatItAnswered) {
  int reconnects = 0;  // a refusal ends the tries: one call, not a retry every 50 ms for 20 s
  Bench bench = dropped_and_resuming(std::chrono::milliseconds(20000), [&reconnects] {
    ++reconnects;
    return restarted_frame();
  });
  PressStatus status;
  bench.poll(20, status);
  EXPECT_EQ(reconnects, 1);
  EXPECT_EQ(status.code, PressStatusCode::link_lost);
  EXPECT_NE(status.message.find("link lost at frame time"), std::string::npos) << status.message;
  EXPECT_NE(status.message.find(
                "; could not resume: the frame answered ERR 30 nothing to resume: the frame is not active"),
            std::string::npos)
      << status.message;
  EXPECT_EQ(status.message.find("within"), std::string::npos) << "it did not wait: " << status.message;
  EXPECT_EQ(bench.press->resumes(), 0u);
}

TEST(WirePress, ResumeTheFrameTakesForAFreshStartSaysSo) {
  Bench bench = dropped_and_resuming(std::chrono::milliseconds(20000), [] {
    auto link = restarted_frame();
    // A frame that ignores `resume`: an OK, without resumed=1, in place of its reply.
    static_cast<LoopbackTransport&>(*link).damage = [](std::string& bytes) {
      if (bytes.starts_with("R "))
        bytes =
            seal("R " + bytes.substr(2, bytes.find(' ', 2) - 2) + " OK clock=virtual slice=0.1 version=1");
    };
    return std::unique_ptr<ByteTransport>(std::move(link));
  });
  PressStatus status;
  bench.poll(20, status);
  EXPECT_EQ(status.code, PressStatusCode::link_lost);
  EXPECT_NE(
      status.message.find("; could not resume: the frame started afresh (its HELLO reply has no resumed=1)"),
      std::string::npos)
      << status.message;
}

// A session driven by hand: commands in, the lines it has for the host out.
struct HandDriven {
  sim::FrameSession session;
  double now = 0.0;  // host s

  explicit HandDriven(double speed) : session(options(speed)) {}
  static sim::SessionOptions options(double speed) {
    sim::SessionOptions options;
    options.specimen_model = "elastic";
    options.speed = speed;
    return options;
  }
  void say(const std::string& body) { session.receive(seal(body), now); }
  // The frame's lines due now, decoded.
  std::vector<FrameLine> heard() {
    std::vector<FrameLine> lines;
    LineSplitter splitter;
    splitter.feed(session.take_output(now));
    std::string line;
    bool overflowed = false;
    while (splitter.next(line, overflowed)) {
      std::string_view body;
      FrameLine decoded;
      std::string detail;
      EXPECT_EQ(unseal(line, body), LineStatus::ok) << line;
      EXPECT_EQ(decode_frame_line(body, decoded, detail), DecodeStatus::ok) << detail;
      lines.push_back(decoded);
    }
    return lines;
  }
  void start_ramp() {
    for (const char* body :
         {"1 HELLO version=1", "2 WATCHDOG timeout=0", "3 ACTIVATE",
          "4 QUEUE kind=ramp mode=position target=nan rate=1e-4 dur=nan sr=10 tag=0", "5 START"})
      say(body);
  }
};

TEST(FrameSession, AVirtualClockFrameDoesNotRunOnCreditBankedByAHostThatIsGone) {
  // A host that granted 10^6 slices and went: until 2026-12-25 the frame ran on for 257 s of frame time in
  // 3 s, to 299 kN, with nobody there.
  HandDriven frame(0.0);
  frame.start_ramp();
  frame.say("0 CREDIT n=1000000");
  frame.session.step(frame.now);
  frame.session.step(frame.now);  // two slices while the host is there
  frame.heard();
  frame.session.detach();
  for (int i = 0; i < 100; ++i) frame.session.step(frame.now += 0.01);
  frame.say("6 HELLO version=1 resume=0.2");  // the last mark: nothing to send again
  frame.say("7 PING");
  const auto lines = frame.heard();
  ASSERT_EQ(lines.size(), 2u) << "only the replies to the HELLO and the PING";
  ASSERT_TRUE(lines[0].type == FrameLine::Type::reply && lines[0].reply.ok()) << lines[0].reply.message;
  ASSERT_EQ(lines[1].type, FrameLine::Type::reply);
  EXPECT_EQ(lines[1].reply.fields.at("t"), "0.2");
}

TEST(FrameSession, ANewCallerGetsNoneOfTheStreamBeforeItsHello) {
  // A real-clock frame streams on after its host's link broke; the next caller hears replies to its own
  // commands (before its HELLO, the refusal), and the stream only after its HELLO (here a resume, which sends
  // the stream again from the mark).
  HandDriven frame(1.0);
  frame.start_ramp();
  double last_mark = -1.0;
  for (int i = 0; i < 30; ++i) {
    frame.session.step(frame.now += 0.01);
    for (const FrameLine& line : frame.heard())
      if (line.type == FrameLine::Type::clock) last_mark = line.clock;
  }
  ASSERT_GT(last_mark, 0.0);
  frame.session.detach();
  for (int i = 0; i < 30; ++i) frame.session.step(frame.now += 0.01);
  frame.say("1 PING");
  const auto before_hello = frame.heard();
  ASSERT_EQ(before_hello.size(), 1u) << "only the PING's reply";
  EXPECT_EQ(before_hello[0].type, FrameLine::Type::reply);
  EXPECT_EQ(before_hello[0].reply.error, ErrorCode::wrong_state);
  frame.say("2 HELLO version=1 resume=" + format_number(last_mark));
  const auto resumed = frame.heard();
  ASSERT_FALSE(resumed.empty());
  EXPECT_EQ(resumed[0].type, FrameLine::Type::reply);
  EXPECT_EQ(resumed[0].reply.fields.at("resumed"), "1");
  ASSERT_GT(resumed.size(), 1u) << "the stream after the mark, sent again";
  for (std::size_t i = 1; i < resumed.size(); ++i) {
    ASSERT_NE(resumed[i].type, FrameLine::Type::reply);
    if (resumed[i].type == FrameLine::Type::sample) {
      EXPECT_GT(resumed[i].sample.time, last_mark);
    }
  }
}

// The replies the frame has for the host now (the stream left out), in order.
std::vector<Reply> replies_heard(HandDriven& frame) {
  std::vector<Reply> replies;
  for (const FrameLine& line : frame.heard())
    if (line.type == FrameLine::Type::reply) replies.push_back(line.reply);
  return replies;
}

// Whether the frame's lines due now include an event of `kind`.
bool event_heard(HandDriven& driven, frame::FrameEventKind kind) {
  for (const FrameLine& line : driven.heard())
    if (line.type == FrameLine::Type::event && line.event.kind == kind) return true;
  return false;
}

void expect_hello_first(const Reply& reply, std::uint32_t id, const std::string& verb) {
  EXPECT_EQ(reply.id, id) << verb;
  EXPECT_EQ(reply.error, ErrorCode::wrong_state) << verb << ": " << reply.message;
  EXPECT_NE(reply.message.find("HELLO first: " + verb + " before HELLO"), std::string::npos) << reply.message;
}

// docs/wire-protocol.md: an e-stop is obeyed from anyone at any time. Until 2026-12-25 one sent to an
// inactive frame, before HELLO or after it, was refused (ERR 30 "ESTOP before ACTIVATE").
TEST(FrameSession, AnEstopIsAnsweredOkBeforeTheHandshakeAndWhileInactive) {
  HandDriven frame(0.0);
  for (const char* body : {"1 ESTOP", "2 HELLO version=1", "3 ESTOP", "4 ACTIVATE", "5 ESTOP",
                           "6 QUEUE kind=hold mode=position dur=1 tag=0", "7 RESET"})
    frame.say(body);
  const auto replies = replies_heard(frame);
  ASSERT_EQ(replies.size(), 7u);
  for (std::size_t i : {0, 1, 2, 3, 4, 6})
    EXPECT_TRUE(replies[i].ok()) << replies[i].id << ": " << replies[i].message;
  // The active frame's e-stop is one as before: commands wait for RESET.
  EXPECT_EQ(replies[5].error, ErrorCode::estopped) << replies[5].message;
}

TEST(FrameSession, EveryCommandButHelloIsRefusedBeforeTheHandshakeAndChangesNothing) {
  // Until 2026-12-25 a frame executed whatever came before a HELLO: a host that skipped the handshake could
  // activate it and run a segment.
  HandDriven frame(0.0);
  const std::vector<std::pair<std::string, std::string>> commands = {
      {"1 IDENT", "IDENT"},
      {"2 SPECIMEN height=0.01 area=1e-4", "SPECIMEN"},
      {"3 WATCHDOG timeout=0.5", "WATCHDOG"},
      {"4 LIMIT id=1 channel=load upper=10 action=stop", "LIMIT"},
      {"5 ACTIVATE", "ACTIVATE"},
      {"6 QUEUE kind=ramp mode=position target=nan rate=1e-4 dur=nan sr=10 tag=0", "QUEUE"},
      {"7 START", "START"},
      {"8 STOP", "STOP"},
      {"9 PING", "PING"},
      {"10 DEACTIVATE", "DEACTIVATE"},
      {"0 CREDIT n=5", "CREDIT"},
      {"0 HB", "HB"}};
  for (const auto& [body, verb] : commands) frame.say(body);
  for (int i = 0; i < 10; ++i) frame.session.step(frame.now += 0.01);
  EXPECT_FALSE(frame.session.streaming()) << "the ACTIVATE before HELLO activated the frame";
  EXPECT_EQ(frame.session.watchdog_timeout(), 0.0);
  const auto refused = frame.heard();
  ASSERT_EQ(refused.size(), commands.size()) << "one refusal per command, and nothing of a stream";
  for (std::size_t i = 0; i < commands.size(); ++i) {
    ASSERT_EQ(refused[i].type, FrameLine::Type::reply) << commands[i].first;
    expect_hello_first(refused[i].reply, i < 10 ? static_cast<std::uint32_t>(i + 1) : 0u, commands[i].second);
  }
  // A refused HELLO leaves the frame waiting for one.
  frame.say("11 HELLO version=2");
  frame.say("12 ACTIVATE");
  auto replies = replies_heard(frame);
  ASSERT_EQ(replies.size(), 2u);
  EXPECT_EQ(replies[0].error, ErrorCode::unsupported_version);
  expect_hello_first(replies[1], 12, "ACTIVATE");
  // After the handshake the usual sequence works: LIMIT is taken (the frame is not active), ACTIVATE too
  // (not "already active"), and the frame streams on credit.
  for (const char* body :
       {"13 HELLO version=1", "14 LIMIT id=1 channel=load lower=-inf upper=1e5 action=stop", "15 ACTIVATE",
        "16 QUEUE kind=ramp mode=position target=nan rate=1e-4 dur=nan sr=10 tag=0", "17 START"})
    frame.say(body);
  replies = replies_heard(frame);
  ASSERT_EQ(replies.size(), 5u);
  for (const Reply& reply : replies) EXPECT_TRUE(reply.ok()) << reply.id << ": " << reply.message;
  frame.say("0 CREDIT n=1");
  frame.session.step(frame.now += 0.01);
  std::size_t samples = 0, marks = 0;
  for (const FrameLine& line : frame.heard()) {
    samples += line.type == FrameLine::Type::sample;
    marks += line.type == FrameLine::Type::clock;
    EXPECT_NE(line.type, FrameLine::Type::reply) << line.reply.message;
  }
  EXPECT_GE(samples, 1u);  // 0.1 s at 10 Hz
  EXPECT_EQ(marks, 1u);
}

TEST(FrameSession, AfterAHostLeftTheNextCallerCannotMoveTheFrameBeforeItsHello) {
  // The served host's link broke mid-ramp; a caller that does not say HELLO is refused everything, and the
  // host that resumes finds its ramp running as it left it.
  HandDriven frame(0.0);
  frame.start_ramp();
  frame.say("0 CREDIT n=2");
  double last_setpoint = 0.0;
  frame.session.step(frame.now);
  frame.session.step(frame.now);
  for (const FrameLine& line : frame.heard())
    if (line.type == FrameLine::Type::sample) last_setpoint = line.sample.setpoint;
  ASSERT_GT(last_setpoint, 0.0);
  frame.session.detach();
  frame.say("6 STOP");
  frame.say("7 QUEUE kind=hold mode=position dur=nan tag=1");
  frame.say("8 DEACTIVATE");
  frame.say("9 SPECIMEN height=0.01 area=1e-4");
  frame.say("0 CREDIT n=100");
  for (int i = 0; i < 20; ++i) frame.session.step(frame.now += 0.01);
  const auto refused = frame.heard();
  ASSERT_EQ(refused.size(), 5u) << "the refusals, and nothing of a stream";
  const char* verbs[] = {"STOP", "QUEUE", "DEACTIVATE", "SPECIMEN", "CREDIT"};
  for (std::size_t i = 0; i < refused.size(); ++i) {
    ASSERT_EQ(refused[i].type, FrameLine::Type::reply);
    expect_hello_first(refused[i].reply, i < 4 ? static_cast<std::uint32_t>(6 + i) : 0u, verbs[i]);
  }
  frame.say("10 HELLO version=1 resume=0.2");
  frame.say("11 PING");
  auto replies = replies_heard(frame);
  ASSERT_EQ(replies.size(), 2u);
  EXPECT_EQ(replies[0].fields["resumed"], "1") << replies[0].message;
  EXPECT_EQ(replies[1].fields["t"], "0.2") << "the refused CREDIT ran the frame";
  frame.say("0 CREDIT n=1");
  frame.session.step(frame.now);
  std::size_t samples = 0;
  for (const FrameLine& line : frame.heard()) {
    ASSERT_NE(line.type, FrameLine::Type::reply) << line.reply.message;
    if (line.type == FrameLine::Type::event) {
      EXPECT_EQ(line.event.kind, frame::FrameEventKind::segment_started) << line.event.message;  // none ended
    }
    if (line.type != FrameLine::Type::sample) continue;
    ++samples;
    EXPECT_EQ(line.sample.tag, 0u);
    EXPECT_GT(line.sample.setpoint, last_setpoint) << "the ramp was stopped";
    last_setpoint = line.sample.setpoint;
  }
  EXPECT_GE(samples, 1u);
}

// The watchdog watches the host: a caller that has not said HELLO, sending HB to a real-clock frame whose
// host is gone, does not feed it, nor do lines that fail their checksum.
TEST(FrameSession, OnlyTheHostsLinesFeedTheWatchdog) {
  HandDriven frame(1.0);
  for (const char* body : {"1 HELLO version=1", "2 WATCHDOG timeout=0.5", "3 ACTIVATE",
                           "4 QUEUE kind=hold mode=position dur=nan sr=10 tag=0", "5 START"})
    frame.say(body);
  frame.session.step(frame.now += 0.01);
  frame.heard();
  frame.session.detach();
  for (int i = 0; i < 100; ++i) {  // 1 s: a refused HB and a damaged line every 50 ms
    frame.now += 0.01;
    if (i % 5 == 0) {
      frame.say("0 HB");
      frame.session.receive("0 HB*0000\n", frame.now);
    }
    frame.session.step(frame.now);
  }
  frame.heard();  // the refusals
  frame.say("6 HELLO version=1 resume=0");
  EXPECT_TRUE(event_heard(frame, frame::FrameEventKind::watchdog))
      << "the frame never held with its host gone";
}

// An e-stop is obeyed before any HELLO: no rule of the protocol stands between it and the drive power.
TEST(FrameSession, AnEstopBeforeTheHandshakeIsObeyed) {
  HandDriven frame(0.0);
  frame.start_ramp();
  frame.say("0 CREDIT n=1");
  frame.session.step(frame.now);
  frame.heard();
  frame.session.detach();
  frame.say("6 ESTOP");
  const auto replies = replies_heard(frame);
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_TRUE(replies[0].ok()) << replies[0].message;
  frame.say("7 HELLO version=1 resume=0.1");
  frame.say("0 CREDIT n=1");  // events caused by a command go out with the next slice
  frame.session.step(frame.now += 0.01);
  EXPECT_TRUE(event_heard(frame, frame::FrameEventKind::estop)) << "the resumed stream shows no e-stop";
}

TEST(FrameSession, APacedFrameKeepsTheLastMinuteOfFrameTimeForAResume) {
  // Paced, the frame closes a slice every 10 ms: until 2026-12-25 it kept 64 slices, 0.64 s, and a host that
  // came back to resume after a second was refused ("not among the last slices").
  HandDriven frame(1.0);
  frame.start_ramp();
  std::vector<double> marks;
  for (int i = 0; i < 7000; ++i) {  // 70 s of frame time
    frame.session.step(frame.now += 0.01);
    for (const FrameLine& line : frame.heard())
      if (line.type == FrameLine::Type::clock) marks.push_back(line.clock);
  }
  ASSERT_GT(marks.back(), 69.0);
  const auto first_mark_after = [&](double time) {
    return *std::lower_bound(marks.begin(), marks.end(), time);
  };
  frame.session.detach();
  frame.say("1 HELLO version=1 resume=" + format_number(first_mark_after(marks.back() - 59.0)));
  auto lines = frame.heard();
  ASSERT_FALSE(lines.empty());
  EXPECT_TRUE(lines[0].type == FrameLine::Type::reply && lines[0].reply.ok()) << lines[0].reply.message;
  // Beyond the minute it is gone, and the frame says so.
  frame.session.detach();
  frame.say("2 HELLO version=1 resume=" + format_number(first_mark_after(marks.back() - 61.0)));
  lines = frame.heard();
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].reply.error, ErrorCode::wrong_state);
  EXPECT_NE(lines[0].reply.message.find("not among the last slices"), std::string::npos)
      << lines[0].reply.message;
}

TEST(FrameSession, AStreamRateWhoseDividerDoesNotFitIsRefused) {
  // sr=1e-300: the servo rate over it, 1e303, passed the whole-number check and then overflowed a uint32.
  HandDriven frame(0.0);
  frame.say("1 HELLO version=1");
  frame.say("2 ACTIVATE");
  frame.say("3 QUEUE kind=hold mode=position dur=1 sr=1e-300 tag=0");
  frame.say("4 QUEUE kind=hold mode=position dur=1 sr=1e-6 tag=0");  // a divider of 10^9 fits
  const auto lines = frame.heard();
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[2].reply.error, ErrorCode::rejected);  // the frame's own rule, the in-process press's too
  EXPECT_NE(lines[2].reply.message.find(
                "stream rate 1e-300 Hz: the servo rate of 1000 Hz divided by it, 1e+303, is "
                "more than a stream divider holds (4294967295)"),
            std::string::npos)
      << lines[2].reply.message;
  EXPECT_TRUE(lines[3].reply.ok()) << lines[3].reply.message;
}

TEST(FrameSession, LimitBoundsThatAreNoIntervalAreRefusedAtLimit) {
  // They were staged with OK, and every ACTIVATE after failed with ERR 31.
  HandDriven frame(0.0);
  frame.say("1 HELLO version=1");
  frame.say("2 LIMIT id=1 channel=load lower=10 upper=-10 action=stop");
  frame.say("3 LIMIT id=2 channel=load lower=nan upper=10 action=stop");
  frame.say("4 LIMIT id=3 channel=load upper=nan action=stop");
  frame.say("5 ACTIVATE");
  const auto lines = frame.heard();
  ASSERT_EQ(lines.size(), 5u);
  for (std::size_t i = 1; i <= 3; ++i) {
    EXPECT_EQ(lines[i].reply.error, ErrorCode::bad_argument) << i;
    EXPECT_NE(lines[i].reply.message.find("limit " + std::to_string(i) + ": lower="), std::string::npos)
        << lines[i].reply.message;
  }
  EXPECT_NE(lines[1].reply.message.find("lower=10 upper=-10 are not an interval"), std::string::npos)
      << lines[1].reply.message;
  EXPECT_TRUE(lines[4].reply.ok()) << "nothing bad was staged: " << lines[4].reply.message;
}

TEST(FrameSession, SpecimenSizesNoLoadFrameHoldsAreRefusedNamingTheFieldAndTheBound) {
  // Until 2026-12-25 a frame took a height or an area of 1e30 or 1e-30, and any grain (nan, inf, -1, 1e30):
  // only a height or area that was not finite and > 0 was refused.
  HandDriven frame(0.0);
  frame.say("1 HELLO version=1");
  ASSERT_EQ(replies_heard(frame).size(), 1u);
  const std::vector<std::pair<std::string, std::string>> refused = {
      {"height=1e30 area=2e-3", "SPECIMEN height=1e+30 is outside 1e-6 to 10 m"},
      {"height=1e-30 area=2e-3", "SPECIMEN height=1e-30 is outside 1e-6 to 10 m"},
      {"height=inf area=2e-3", "SPECIMEN height=inf is not a finite number (1e-6 to 10 m)"},
      {"height=nan area=2e-3", "SPECIMEN height=nan is not a finite number"},
      {"height=0 area=2e-3", "SPECIMEN height=0 must be > 0 (1e-6 to 10 m)"},
      {"height=0.0762 area=1e30", "SPECIMEN area=1e+30 is outside 1e-12 to 100 m^2 (a side of 1e-6 to 10 m)"},
      {"height=0.0762 area=1e-30", "SPECIMEN area=1e-30 is outside 1e-12 to 100 m^2"},
      {"height=0.0762 area=-2e-3", "SPECIMEN area=-0.002 must be > 0"},
      {"height=0.0762 area=-inf", "SPECIMEN area=-inf is not a finite number"},
      {"height=0.0762 area=2e-3 grain=1e30",
       "SPECIMEN grain=1e+30 is outside 0 (not granular) or 1e-6 to 10 m"},
      {"height=0.0762 area=2e-3 grain=1e-30",
       "SPECIMEN grain=1e-30 is outside 0 (not granular) or 1e-6 to 10 m"},
      {"height=0.0762 area=2e-3 grain=-3.55e-4", "SPECIMEN grain=-0.000355 is negative"},
      {"height=0.0762 area=2e-3 grain=nan", "SPECIMEN grain=nan is not a finite number"},
      {"height=0.0762 area=2e-3 grain=inf", "SPECIMEN grain=inf is not a finite number"}};
  std::uint32_t id = 2;
  for (const auto& [fields, message] : refused) {
    frame.say(std::to_string(id++) + " SPECIMEN " + fields);
    const auto replies = replies_heard(frame);
    ASSERT_EQ(replies.size(), 1u) << fields;
    EXPECT_EQ(replies[0].error, ErrorCode::rejected) << fields << ": " << replies[0].message;
    EXPECT_NE(replies[0].message.find(message), std::string::npos) << fields << ": " << replies[0].message;
  }
  // The bounds themselves, and no grain, are specimens.
  for (const char* fields : {"height=1e-6 area=1e-12 grain=1e-6", "height=10 area=100 grain=10",
                             "height=0.0762 area=2e-3 grain=0", "height=0.0762 area=2e-3"}) {
    frame.say(std::to_string(id++) + " SPECIMEN " + fields);
    const auto replies = replies_heard(frame);
    ASSERT_EQ(replies.size(), 1u) << fields;
    EXPECT_TRUE(replies[0].ok()) << fields << ": " << replies[0].message;
  }
}

TEST(FrameSession, TheShippedProtocolsSpecimensAreAccepted) {
  // As the driver sends them: SPECIMEN with the protocol's sample geometry.
  std::size_t count = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(PRESSRIG_SOURCE_DIR) + "/protocols")) {
    if (entry.path().extension() != ".json") continue;
    ++count;
    const frame::SpecimenGeometry geometry = protocol::load_protocol(entry.path().string()).sample.geometry();
    for (const char* model : {"elastic", "granular"}) {
      sim::SessionOptions options = HandDriven::options(0.0);
      options.specimen_model = model;
      sim::FrameSession session(options);
      Command hello;
      hello.id = 1;
      hello.verb = Verb::hello;
      Command specimen;
      specimen.id = 2;
      specimen.verb = Verb::specimen;
      specimen.specimen = geometry;
      session.receive(seal(encode(hello)) + seal(encode(specimen)), 0.0);
      const std::string out = session.take_output(0.0);
      EXPECT_NE(out.find("R 2 OK"), std::string::npos) << entry.path() << " (" << model << "): " << out;
    }
  }
  EXPECT_GE(count, 5u);
}

TEST(WireUri, ParsesTcpAndSerialWithOptions) {
  const WireUri tcp = parse_wire_uri("tcp://10.0.0.5:5025?timeout=0.5&stall=3&watchdog=0&window=4");
  EXPECT_EQ(tcp.kind, WireUri::Kind::tcp);
  EXPECT_EQ(tcp.host, "10.0.0.5");
  EXPECT_EQ(tcp.port, 5025);
  EXPECT_EQ(tcp.options.io_timeout, std::chrono::milliseconds(500));
  EXPECT_EQ(tcp.options.stream_timeout, std::chrono::milliseconds(3000));
  EXPECT_EQ(tcp.options.frame_watchdog, 0.0);
  EXPECT_EQ(tcp.options.credit_window, 4u);
  EXPECT_EQ(tcp.options.resume_within, std::chrono::milliseconds(0));
  EXPECT_EQ(parse_wire_uri("tcp://h:1?resume=2.5").options.resume_within, std::chrono::milliseconds(2500));
  const WireUri serial =
      parse_wire_uri("serial:/dev/ttyUSB0?baud=9600&parity=even&flow=hardware&stop=2&data=7");
  EXPECT_EQ(serial.kind, WireUri::Kind::serial);
  EXPECT_EQ(serial.device, "/dev/ttyUSB0");
  EXPECT_EQ(serial.serial.baud, 9600u);
  EXPECT_EQ(serial.serial.parity, SerialSettings::Parity::even);
  EXPECT_EQ(serial.serial.flow, SerialSettings::FlowControl::hardware);
  EXPECT_EQ(serial.serial.stop_bits, 2u);
  EXPECT_EQ(serial.serial.data_bits, 7u);
  EXPECT_EQ(parse_wire_uri("serial:/dev/ttyS0").serial.baud, 115200u);
}

// An IPv6 host in brackets (RFC 3986), as `pressrig sim` now prints it: until 2026-12-25 the brackets were
// taken as part of the host name ("cannot resolve the host"), and sim printed tcp://::1:PORT.
TEST(WireUri, AnIpv6HostIsWrittenInBrackets) {
  const WireUri v6 = parse_wire_uri("tcp://[::1]:5025");
  EXPECT_EQ(v6.host, "::1");
  EXPECT_EQ(v6.port, 5025);
  EXPECT_EQ(tcp_uri("::1", 5025), "tcp://[::1]:5025");
  EXPECT_EQ(tcp_uri("127.0.0.1", 5025), "tcp://127.0.0.1:5025");
  EXPECT_EQ(parse_wire_uri(tcp_uri("fe80::1", 7)).host, "fe80::1");
  // without brackets, tcp://2001:db8::1 had read as host "2001:db8:" and port 1
  for (const char* bad :
       {"tcp://[::1:5025", "tcp://::1]:5025", "tcp://[]x:1", "tcp://2001:db8::1", "tcp://::1:80"}) {
    try {
      parse_wire_uri(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const PressError& error) {
      EXPECT_NE(std::string(error.what()).find(bad), std::string::npos) << error.what();
    }
  }
}

TEST(WireUri, MalformedUrisThrowNamingTheUri) {
  for (const char* bad :
       {"tcp://host", "tcp://:80", "tcp://h:0", "tcp://h:70000", "serial:", "serial:/dev/x?baud=fast",
        "serial:/dev/x?parity=mark", "tcp://h:1?baud=9600", "tcp://h:1?window=0", "tcp://h:1?x"}) {
    try {
      parse_wire_uri(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const PressError& error) {
      EXPECT_NE(std::string(error.what()).find(bad), std::string::npos) << error.what();
    }
  }
}

// Values that parse but make a run impossible: each refused naming the option and what it needs.
TEST(WireUri, OptionsNoRunCanWorkWithAreRefusedSayingWhy) {
  const std::vector<std::pair<const char*, const char*>> cases = {
      {"tcp://h:1?timeout=0", "timeout=0: at least 0.05 s"},
      {"tcp://h:1?stall=0", "stall=0: at least 0.2 s"},
      {"tcp://h:1?watchdog=0.1", "watchdog=0.1: at least 1 s (or 0: off), twice the host's 0.5 s heartbeat"},
      {"tcp://h:1?timeout=1&timeout=2", "timeout is given twice"},
      {"serial:/dev/x?baud=12345", "baud=12345: expected a serial line rate"},
      // a 5- or 6-bit line cannot carry the protocol's printable ASCII (data=5 completed a run on a pty)
      {"serial:/dev/x?data=5", "data: expected 7 or 8 bits"},
      {"serial:/dev/x?data=6", "data: expected 7 or 8 bits"},
      // which options the transport takes, not only that this one is unknown
      {"tcp://h:1?baud=9600", "unknown option \"baud\" (tcp:// takes timeout, stall, watchdog"},
      {"serial:/dev/x?bogus=1", "unknown option \"bogus\" (serial: takes baud, parity"},
  };
  for (const auto& [uri, expected] : cases) {
    try {
      parse_wire_uri(uri);
      ADD_FAILURE() << uri << " was accepted";
    } catch (const PressError& error) {
      EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
    }
  }
  EXPECT_EQ(parse_wire_uri("tcp://h:1?watchdog=0").options.frame_watchdog, 0.0);  // off
  EXPECT_EQ(parse_wire_uri("serial:/dev/x?baud=921600").serial.baud, 921600u);
}

TEST(WireUri, SerialDeviceThatDoesNotExistIsAPressError) {
  EXPECT_THROW(open_wire_press("serial:/nonexistent/tty?baud=115200"), PressError);
}

// What a frame streamed into a line before this host opened it (to a host that died: the frame goes on
// streaming, and `pressrig sim --pty` holds its end of the pty open) is not this session's, and is dropped
// when the line is opened. The next caller had read it, starting mid-line.
TEST(SerialTransport, OpeningALineDropsWhatWaitedInIt) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  const std::string device = ::ptsname(master);
  const int held = ::open(device.c_str(), O_RDWR | O_NOCTTY);  // as the frame server holds it
  ASSERT_GE(held, 0);
  const std::string stale = "01.95245742797852 load 1*3A21\n" + seal("C 1.9");
  ASSERT_EQ(::write(master, stale.data(), stale.size()), static_cast<ssize_t>(stale.size()));
  pollfd waiting{held, POLLIN, 0};
  ASSERT_EQ(::poll(&waiting, 1, 5000), 1) << "the stale bytes never reached the line";

  auto line = open_serial(device, SerialSettings{});
  const std::string fresh = seal("R 1 OK clock=real slice=0.1 version=1");
  ASSERT_EQ(::write(master, fresh.data(), fresh.size()), static_cast<ssize_t>(fresh.size()));
  std::string received;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (received.size() < fresh.size() && std::chrono::steady_clock::now() < deadline)
    line->read_some(received, std::chrono::milliseconds(100));
  EXPECT_EQ(received, fresh);
  line->close();
  ::close(held);
  ::close(master);
}

// A regular file or /dev/null named as the line said "Inappropriate ioctl for device".
TEST(WireUri, ADeviceThatIsNoTerminalIsSaidToBeNone) {
  for (const char* path : {"/dev/null", "/proc/self/status"}) {
    try {
      open_wire_press(std::string("serial:") + path);
      ADD_FAILURE() << path << " was opened";
    } catch (const PressError& error) {
      EXPECT_NE(std::string(error.what()).find("cannot open: not a terminal or serial device"),
                std::string::npos)
          << error.what();
    }
  }
}

}  // namespace
}  // namespace pressrig::wire
