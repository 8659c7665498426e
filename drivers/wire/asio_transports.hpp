// The two Boost.Asio transports: a TCP socket and a serial port. Each connects in its factory (throws
// TransportError naming the endpoint); see byte_transport.hpp for the rest of the lifecycle.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "drivers/wire/byte_transport.hpp"

namespace pressrig::wire {

std::unique_ptr<ByteTransport> connect_tcp(const std::string& host, std::uint16_t port,
                                           std::chrono::milliseconds connect_timeout);

struct SerialSettings {
  enum class Parity { none, even, odd };
  enum class FlowControl { none, software, hardware };
  unsigned baud = 115200;
  Parity parity = Parity::none;
  FlowControl flow = FlowControl::none;
  unsigned data_bits = 8;
  unsigned stop_bits = 1;  // 1 or 2
};

// Locks the device (flock, exclusive) before it touches the line, until close(): while one host holds it,
// another opener (this driver, or a tool that keeps the convention) gets TransportError "another process
// holds this device", having sent nothing.
std::unique_ptr<ByteTransport> open_serial(const std::string& device, const SerialSettings& settings);

}  // namespace pressrig::wire
