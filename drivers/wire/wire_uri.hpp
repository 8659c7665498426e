// Press URIs of the wire driver, parsed once at configuration time (throws PressError naming the URI):
//   tcp://HOST:PORT[?OPTIONS]
//   serial:DEVICE[?baud=115200&parity=none|even|odd&flow=none|software|hardware&data=8&stop=1&OPTIONS]
// OPTIONS (either transport): timeout=S (reply timeout), stall=S (stream silence = link lost),
// watchdog=S (the frame's host watchdog, 0 = off), window=N (virtual-clock credit window), connect=S,
// resume=S (when the link breaks, reconnect and resume the stream, trying for at most S; default 0 = off).
// Pure functions, safe from any thread; the transport factory they return is called on the press's thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "drivers/press.hpp"
#include "drivers/wire/asio_transports.hpp"
#include "drivers/wire/wire_press.hpp"

namespace pressrig::wire {

struct WireUri {
  enum class Kind { tcp, serial };
  Kind kind = Kind::tcp;
  std::string host;
  std::uint16_t port = 0;
  std::string device;
  SerialSettings serial;
  WireOptions options;
  std::chrono::milliseconds connect_timeout{5000};
};

bool is_wire_uri(const std::string& uri);
// An IPv6 host is written in brackets, tcp://[::1]:5025 (RFC 3986); `host` then holds it without them.
WireUri parse_wire_uri(const std::string& uri);

// Connects (throws PressError naming the URI when the link cannot be opened) and returns the driver.
std::unique_ptr<WirePress> open_wire_press(const std::string& uri);

}  // namespace pressrig::wire
