// The TCP frame serves one host at a time: a caller while the served host talks is turned away with
// `R ? ERR 32`; once the served host has been silent for half its watchdog period (at least 1 s, 2 s without
// a watchdog), the caller is served instead, before the watchdog holds the frame. That is what lets a host
// whose link broke without a word reaching the frame (a half-open connection) come back and resume. A serial
// line (a pty here) cannot tell two hosts apart: there the driver's exclusive lock on the device keeps a
// second host off the line before it sends anything.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <memory>
#include <thread>

#include "drivers/wire/wire_press.hpp"
#include "drivers/wire/wire_uri.hpp"
#include "wire_test_support.hpp"

namespace pressrig::test {

using pressrig::PollResult;
using pressrig::PressStatus;
namespace {

sim::SessionOptions elastic_frame() {
  sim::SessionOptions options;
  options.specimen_model = "elastic";
  return options;
}

TEST(ListenerHosts, ACallerWhileTheHostTalksIsTurnedAwayAndACallerAfterItFellSilentIsServed) {
  ListenerThread frame("tcp", elastic_frame());
  ASSERT_TRUE(frame.failure().empty()) << frame.failure();
  RawClient served(frame.connect());
  ASSERT_TRUE(served.command("HELLO version=1").value_or(wire::Reply{}).ok());
  ASSERT_TRUE(
      served.command("WATCHDOG timeout=2").value_or(wire::Reply{}).ok());  // gone after 1 s of silence

  RawClient caller(frame.connect());
  const auto refusal = caller.next();
  ASSERT_TRUE(refusal && refusal->type == wire::FrameLine::Type::reply);
  EXPECT_FALSE(refusal->reply.id_known);
  EXPECT_EQ(refusal->reply.error, wire::ErrorCode::busy);
  EXPECT_NE(refusal->reply.message.find("serves the host connected from 127.0.0.1"), std::string::npos)
      << refusal->reply.message;
  const auto still = served.command("PING");
  ASSERT_TRUE(still && still->ok());  // the served host keeps its frame

  std::this_thread::sleep_for(std::chrono::milliseconds(1300));  // silent past half its watchdog period
  RawClient next_host(frame.connect());
  const auto hello = next_host.command("HELLO version=1");
  ASSERT_TRUE(hello && hello->ok());
  EXPECT_TRUE(served.closed_by_frame());
}

// A link that breaks on the host's side only, from `broken` on, while the connection stays open at the frame
// (kept alive by the caller's own reference), silent. How the host sees it:
// - reported: reads and writes fail (a half-open link the host's stack notices);
// - silent: what the host writes goes nowhere and nothing comes back, and nothing says so (a pulled cable on
//   TCP: no EOF, no error).
class BrokenLink : public wire::ByteTransport {
 public:
  enum class Seen { reported, silent };
  BrokenLink(std::shared_ptr<wire::ByteTransport> inner, std::shared_ptr<std::atomic<bool>> broken, Seen seen)
      : inner_(std::move(inner)), broken_(std::move(broken)), seen_(seen) {}
  wire::TransportStatus write(std::string_view bytes, std::chrono::milliseconds timeout) override {
    if (!*broken_) return inner_->write(bytes, timeout);
    if (seen_ == Seen::silent) return {};
    return {wire::TransportStatus::Code::closed, "half-open: broken"};
  }
  wire::TransportStatus read_some(std::string& received, std::chrono::milliseconds timeout) override {
    if (!*broken_) return inner_->read_some(received, timeout);
    if (seen_ == Seen::reported) return {wire::TransportStatus::Code::closed, "half-open: broken"};
    std::this_thread::sleep_for(timeout);
    return {wire::TransportStatus::Code::timeout, "frozen"};
  }
  void close() override {
    if (!*broken_) inner_->close();
  }
  std::string endpoint() const override { return inner_->endpoint(); }

 private:
  std::shared_ptr<wire::ByteTransport> inner_;
  std::shared_ptr<std::atomic<bool>> broken_;
  Seen seen_;
};

// A press on the line, its stream started; polls until a failure or `polls` polls, checking the sequence and
// counting the frame's watchdog holds.
struct RunningPress {
  wire::WirePress press;
  std::uint64_t next_sequence = 0;
  std::size_t watchdog_events = 0;

  RunningPress(std::unique_ptr<wire::ByteTransport> link, wire::WireOptions options = {})
      : press(std::move(link), std::move(options)) {
    press.configure({0.0762, 2.027e-3, 0.0});
    EXPECT_TRUE(press.activate({}).ok());
    frame::Segment hold;
    hold.kind = frame::SegmentKind::hold;
    hold.duration = 100.0;
    EXPECT_TRUE(press.queue(hold).ok());
    EXPECT_TRUE(press.start().ok());
  }

  PressStatus poll(int polls) {
    for (int i = 0; i < polls; ++i) {
      PollResult result;
      press.poll(result, std::chrono::milliseconds(100));
      for (const frame::Sample& sample : result.samples) EXPECT_EQ(sample.sequence, next_sequence++);
      for (const frame::FrameEvent& event : result.events)
        watchdog_events += event.kind == frame::FrameEventKind::watchdog;
      if (!result.status.ok()) return result.status;
    }
    return PressStatus::success();
  }
};

TEST(ListenerHosts, AHostWhoseLinkBrokeHalfOpenResumesOnceTheFrameTakesItForGone) {
  ListenerThread frame("tcp", elastic_frame());
  ASSERT_TRUE(frame.failure().empty()) << frame.failure();
  const std::shared_ptr<wire::ByteTransport> first = frame.connect();
  auto broken = std::make_shared<std::atomic<bool>>(false);
  wire::WireOptions options;
  options.resume_within = std::chrono::milliseconds(6000);
  options.reconnect = [&] { return frame.connect(); };
  RunningPress press(std::make_unique<BrokenLink>(first, broken, BrokenLink::Seen::reported), options);
  ASSERT_TRUE(press.poll(3).ok());
  *broken = true;  // the frame still holds the old connection open: the first calls are turned away
  const PressStatus status = press.poll(5);
  EXPECT_TRUE(status.ok()) << status.message;
  EXPECT_EQ(press.press.resumes(), 1u);
  EXPECT_GT(press.next_sequence, 30u);
  EXPECT_EQ(press.watchdog_events, 0u) << "resumed before the frame's watchdog (2 s) held it";
}

// On TCP a pulled cable shows only as a stalled stream. With ?resume that is a lost link like any other: the
// host calls again, is served once the frame takes the silent connection for gone, and goes on.
TEST(ListenerHosts, AStreamStalledOnASilentLinkIsResumed) {
  ListenerThread frame("tcp", elastic_frame());
  ASSERT_TRUE(frame.failure().empty()) << frame.failure();
  auto frozen = std::make_shared<std::atomic<bool>>(false);
  wire::WireOptions options;
  options.stream_timeout = std::chrono::milliseconds(500);
  options.resume_within = std::chrono::milliseconds(8000);
  options.reconnect = [&] { return frame.connect(); };
  // held here too, so that the frame's end of the connection stays open, silent, once the press drops it
  const std::shared_ptr<wire::ByteTransport> first = frame.connect();
  RunningPress press(std::make_unique<BrokenLink>(first, frozen, BrokenLink::Seen::silent), options);
  ASSERT_TRUE(press.poll(3).ok());
  *frozen = true;
  const PressStatus status = press.poll(40);
  EXPECT_TRUE(status.ok()) << status.message;
  EXPECT_EQ(press.press.resumes(), 1u);
  EXPECT_GT(press.next_sequence, 30u);
}

// An operator's Ctrl-C began the safe ending, and then the link broke: the unload needs the link, so the
// press still resumes it (the interrupt ends only a window it comes during).
TEST(ListenerHosts, ALinkThatBreaksDuringTheSafeEndingIsStillResumed) {
  ListenerThread frame("tcp", elastic_frame());
  ASSERT_TRUE(frame.failure().empty()) << frame.failure();
  const std::shared_ptr<wire::ByteTransport> first = frame.connect();
  auto broken = std::make_shared<std::atomic<bool>>(false);
  wire::WireOptions options;
  options.resume_within = std::chrono::milliseconds(6000);
  options.reconnect = [&] { return frame.connect(); };
  RunningPress press(std::make_unique<BrokenLink>(first, broken, BrokenLink::Seen::reported), options);
  std::atomic<bool> abort_requested{false};
  press.press.watch_abort(&abort_requested);
  ASSERT_TRUE(press.poll(3).ok());
  abort_requested = true;
  *broken = true;
  const PressStatus status = press.poll(5);
  EXPECT_TRUE(status.ok()) << status.message;
  EXPECT_EQ(press.press.resumes(), 1u);
}

// What a second host opening `device` is told, or empty when it got the line.
std::string refusal_of_second_opener(const std::string& device) {
  try {
    wire::open_serial(device, {});
  } catch (const wire::TransportError& refused) {
    return refused.what();
  }
  return {};
}

TEST(ListenerHosts, ASecondHostOnTheSerialLineIsRefusedBeforeItSendsAndTheFirstRunsOn) {
  ListenerThread frame("pty", elastic_frame());
  ASSERT_TRUE(frame.failure().empty()) << frame.failure();
  const std::string link = frame.uri().substr(7);  // "serial:PATH"
  const std::string tty = std::filesystem::canonical(link).string();
  ASSERT_TRUE(tty.starts_with("/dev/pts/")) << tty;
  {
    RunningPress first(frame.connect());
    ASSERT_TRUE(first.poll(3).ok());
    try {
      wire::open_wire_press(frame.uri());
      ADD_FAILURE() << "a second host got the line the first one holds";
    } catch (const PressError& refused) {
      EXPECT_NE(std::string(refused.what()).find("serial:" + link + " "), std::string::npos)
          << refused.what();
      EXPECT_NE(std::string(refused.what()).find("another process holds this device"), std::string::npos)
          << refused.what();
    }
    // The same device by its own name (the pty's slave) is the same lock.
    const std::string by_name = refusal_of_second_opener(tty);
    EXPECT_NE(by_name.find("serial:" + tty + " "), std::string::npos) << by_name;
    EXPECT_NE(by_name.find("another process holds this device"), std::string::npos) << by_name;
    // Nothing reached the frame: the first host's session and stream go on, without a gap (poll() checks
    // each sample's sequence), where a HELLO would have reset it.
    const std::uint64_t before = first.next_sequence;
    for (int i = 0; i < 50 && first.next_sequence == before; ++i) ASSERT_TRUE(first.poll(1).ok());
    EXPECT_GT(first.next_sequence, before) << "the stream stopped";
  }
  EXPECT_EQ(refusal_of_second_opener(link), "") << "the lock outlived the press that held it";
}

TEST(ListenerHosts, AResumedSerialLinkHoldsTheLockOnItsNewDescriptor) {
  sim::SessionOptions session = elastic_frame();
  session.faults.drop_at = 0.3;  // the pty hangs up; a new one takes its place at the same path
  ListenerThread frame("pty", session);
  ASSERT_TRUE(frame.failure().empty()) << frame.failure();
  const std::string link = frame.uri().substr(7);
  wire::WireOptions options;
  options.resume_within = std::chrono::milliseconds(3000);
  options.reconnect = [&] { return frame.connect(); };
  {
    RunningPress press(frame.connect(), options);
    for (int i = 0; i < 50 && press.press.resumes() == 0; ++i) ASSERT_TRUE(press.poll(1).ok());
    ASSERT_EQ(press.press.resumes(), 1u);
    ASSERT_TRUE(press.poll(2).ok());
    EXPECT_NE(refusal_of_second_opener(link).find("another process holds this device"), std::string::npos);
    const PressStatus status = press.poll(2);
    EXPECT_TRUE(status.ok()) << status.message;
  }
  EXPECT_EQ(refusal_of_second_opener(link), "") << "the lock outlived the press that held it";
}

}  // namespace
}  // namespace pressrig::test
