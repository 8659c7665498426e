// ByteTransport: one bidirectional byte stream to a frame (TCP socket or serial line), with timeouts.
//
// The wire driver talks through this and never knows which transport it has (after EPICS asyn's octet
// interface). Lifecycle: opened (connected) by its factory, which throws TransportError with the endpoint and
// the reason; then write/read until close(). Threading: one thread (the driver's) calls everything. Once
// open, nothing throws: every call returns a TransportStatus.
#pragma once

#include <chrono>
#include <stdexcept>
#include <string>
#include <string_view>

namespace pressrig::wire {

class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TransportStatus {
  enum class Code { ok, timeout, closed, error };
  Code code = Code::ok;
  std::string message;

  bool ok() const { return code == Code::ok; }
};

class ByteTransport {
 public:
  virtual ~ByteTransport() = default;

  // Writes all of `bytes` or fails; a timeout leaves the stream in an unknown state (treat it as lost).
  virtual TransportStatus write(std::string_view bytes, std::chrono::milliseconds timeout) = 0;
  // Appends what arrives to `received`, waiting at most `timeout` for the first byte; timeout is not an error
  // of the stream (the call can be repeated).
  virtual TransportStatus read_some(std::string& received, std::chrono::milliseconds timeout) = 0;
  virtual void close() = 0;
  // "tcp://127.0.0.1:5555", "serial:/dev/ttyUSB0 115200 8N1": for messages and the run's record.
  virtual std::string endpoint() const = 0;
};

}  // namespace pressrig::wire
