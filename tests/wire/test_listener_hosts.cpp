// The TCP frame serves one host at a time: a caller while the served host talks is turned away with
// `R ? ERR 32`; once the served host has been silent for half its watchdog period (at least 1 s, 2 s without
// a watchdog), the caller is served instead, before the watchdog holds the frame. That is what lets a host
// whose link broke without a word reaching the frame (a half-open connection) come back and resume.
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <thread>

#include "drivers/wire/wire_press.hpp"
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

// A link that breaks on the host's side only: reads and writes fail for the host, while the connection
// stays open at the frame (kept alive by `keep`), silent.
class HalfOpenLink : public wire::ByteTransport {
 public:
  HalfOpenLink(std::shared_ptr<wire::ByteTransport> inner, std::shared_ptr<std::atomic<bool>> broken)
      : inner_(std::move(inner)), broken_(std::move(broken)) {}
  wire::TransportStatus write(std::string_view bytes, std::chrono::milliseconds timeout) override {
    if (*broken_) return {wire::TransportStatus::Code::closed, "half-open: broken"};
    return inner_->write(bytes, timeout);
  }
  wire::TransportStatus read_some(std::string& received, std::chrono::milliseconds timeout) override {
    if (*broken_) return {wire::TransportStatus::Code::closed, "half-open: broken"};
    return inner_->read_some(received, timeout);
  }
  void close() override {
    if (!*broken_) inner_->close();
  }
  std::string endpoint() const override { return inner_->endpoint(); }

 private:
  std::shared_ptr<wire::ByteTransport> inner_;
  std::shared_ptr<std::atomic<bool>> broken_;
};

TEST(ListenerHosts, AHostWhoseLinkBrokeHalfOpenResumesOnceTheFrameTakesItForGone) {
  ListenerThread frame("tcp", elastic_frame());
  ASSERT_TRUE(frame.failure().empty()) << frame.failure();
  const std::shared_ptr<wire::ByteTransport> first = frame.connect();
  auto broken = std::make_shared<std::atomic<bool>>(false);
  wire::WireOptions options;
  options.resume_within = std::chrono::milliseconds(6000);
  options.reconnect = [&] { return frame.connect(); };
  wire::WirePress press(std::make_unique<HalfOpenLink>(first, broken), options);
  press.configure({0.0762, 2.027e-3, 0.0});
  ASSERT_TRUE(press.activate({}).ok());
  frame::Segment hold;
  hold.kind = frame::SegmentKind::hold;
  hold.duration = 100.0;
  ASSERT_TRUE(press.queue(hold).ok());
  ASSERT_TRUE(press.start().ok());
  std::uint64_t next_sequence = 0;
  std::size_t watchdog_events = 0;
  auto poll_samples = [&](int polls) {
    for (int i = 0; i < polls; ++i) {
      PollResult result;
      press.poll(result, std::chrono::milliseconds(100));
      for (const frame::Sample& sample : result.samples) EXPECT_EQ(sample.sequence, next_sequence++);
      for (const frame::FrameEvent& event : result.events)
        watchdog_events += event.kind == frame::FrameEventKind::watchdog;
      if (!result.status.ok()) return result.status;
    }
    return PressStatus::success();
  };
  ASSERT_TRUE(poll_samples(3).ok());
  *broken = true;  // the frame still holds the old connection open: the first calls are turned away
  const PressStatus status = poll_samples(5);
  EXPECT_TRUE(status.ok()) << status.message;
  EXPECT_EQ(press.resumes(), 1u);
  EXPECT_GT(next_sequence, 30u);
  EXPECT_EQ(watchdog_events, 0u) << "resumed before the frame's watchdog (2 s) held it";
}

}  // namespace
}  // namespace pressrig::test
