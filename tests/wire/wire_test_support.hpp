// Test support for the wire suites: a frame listener on a thread (TCP on 127.0.0.1 or a pty), and a raw
// line client that speaks the protocol by hand. Every wait is bounded.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "drivers/wire/asio_transports.hpp"
#include "drivers/wire/frame_listener.hpp"
#include "drivers/wire/line_framing.hpp"
#include "drivers/wire/wire_messages.hpp"

namespace pressrig::test {

inline std::string unique_pty_path() {
  static int counter = 0;
  return "/tmp/pressrig-wire-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
}

// Serves sim::FrameSession on a thread until destroyed. kind: "tcp" or "pty".
class ListenerThread {
 public:
  ListenerThread(const std::string& kind, sim::SessionOptions session) {
    wire::ListenerOptions options;
    options.session = std::move(session);
    options.on_ready = [this](const std::string& uri) {
      std::lock_guard lock(mutex_);
      uri_ = uri;
      ready_.notify_all();
    };
    const std::string pty_path = unique_pty_path();
    thread_ = std::thread([this, kind, options, pty_path] {
      try {
        if (kind == "tcp")
          wire::serve_tcp("127.0.0.1", 0, options, stop_);
        else
          wire::serve_pty(pty_path, options, stop_);
      } catch (const std::exception& error) {
        std::lock_guard lock(mutex_);
        failure_ = error.what();
        ready_.notify_all();
      }
    });
    std::unique_lock lock(mutex_);
    ready_.wait_for(lock, std::chrono::seconds(5), [this] { return !uri_.empty() || !failure_.empty(); });
  }
  ~ListenerThread() {
    stop_ = true;
    thread_.join();
  }

  const std::string& uri() const { return uri_; }
  const std::string& failure() const { return failure_; }

  std::unique_ptr<wire::ByteTransport> connect() const {
    if (uri_.starts_with("tcp://")) {
      const auto colon = uri_.rfind(':');
      return wire::connect_tcp("127.0.0.1", static_cast<std::uint16_t>(std::stoi(uri_.substr(colon + 1))),
                               std::chrono::seconds(2));
    }
    return wire::open_serial(uri_.substr(7), {});
  }

 private:
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable ready_;
  std::string uri_;
  std::string failure_;
  std::thread thread_;
};

// Speaks raw lines: sends bodies (sealed, or as given), reads frame lines one at a time.
class RawClient {
 public:
  explicit RawClient(std::unique_ptr<wire::ByteTransport> transport) : transport_(std::move(transport)) {}

  void send(const std::string& body) { send_bytes(wire::seal(body)); }
  void send_bytes(const std::string& bytes) {
    ASSERT_TRUE(transport_->write(bytes, std::chrono::seconds(2)).ok());
  }

  // The next line from the frame, decoded; nullopt when nothing complete came within `patience`.
  std::optional<wire::FrameLine> next(std::chrono::milliseconds patience = std::chrono::milliseconds(2000)) {
    const auto deadline = std::chrono::steady_clock::now() + patience;
    for (;;) {
      std::string line;
      bool overflowed = false;
      if (splitter_.next(line, overflowed)) {
        std::string_view body;
        EXPECT_FALSE(overflowed);
        EXPECT_EQ(wire::unseal(line, body), wire::LineStatus::ok) << line;
        wire::FrameLine decoded;
        std::string detail;
        EXPECT_EQ(wire::decode_frame_line(body, decoded, detail), wire::DecodeStatus::ok)
            << detail << ": " << line;
        return decoded;
      }
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline) return std::nullopt;
      std::string received;
      const auto status = transport_->read_some(
          received, std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now) +
                        std::chrono::milliseconds(1));
      if (!status.ok() && status.code != wire::TransportStatus::Code::timeout) return std::nullopt;
      splitter_.feed(received);
    }
  }

  // Whether the frame closed the connection within `patience` (lines still arriving are read and dropped).
  bool closed_by_frame(std::chrono::milliseconds patience = std::chrono::milliseconds(2000)) {
    const auto deadline = std::chrono::steady_clock::now() + patience;
    for (auto now = std::chrono::steady_clock::now(); now < deadline;
         now = std::chrono::steady_clock::now()) {
      std::string received;
      const auto status = transport_->read_some(
          received, std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now));
      if (status.code == wire::TransportStatus::Code::closed ||
          status.code == wire::TransportStatus::Code::error)
        return true;
    }
    return false;
  }

  // Skips stream lines until the reply; nullopt on timeout.
  std::optional<wire::Reply> reply(std::chrono::milliseconds patience = std::chrono::milliseconds(2000)) {
    while (auto line = next(patience))
      if (line->type == wire::FrameLine::Type::reply) return line->reply;
    return std::nullopt;
  }

  // Sends `<id> body` and returns its reply.
  std::optional<wire::Reply> command(const std::string& body) {
    const std::uint32_t id = next_id_++;
    send(std::to_string(id) + " " + body);
    auto answer = reply();
    if (answer) {
      EXPECT_TRUE(!answer->id_known || answer->id == id) << body;
    }
    return answer;
  }

 private:
  std::unique_ptr<wire::ByteTransport> transport_;
  wire::LineSplitter splitter_;
  std::uint32_t next_id_ = 1;
};

}  // namespace pressrig::test
