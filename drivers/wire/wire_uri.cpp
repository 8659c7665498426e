#include "drivers/wire/wire_uri.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "drivers/wire/wire_text.hpp"

namespace pressrig::wire {

namespace {

[[noreturn]] void bad(const std::string& uri, const std::string& why) {
  throw PressError("press URI \"" + uri + "\": " + why);
}

// `least`: the shortest time the option can work with (s); 0 is also taken when `zero_is_off`.
std::chrono::milliseconds duration_option(const std::string& uri, const std::string& key,
                                          const std::string& value, double least, bool zero_is_off,
                                          const char* why_least) {
  double seconds = 0.0;
  if (!parse_number(value, seconds) || !(seconds >= 0.0) || seconds > 86400.0)
    bad(uri, key + "=" + value + ": expected seconds between 0 and 86400");
  if (!(zero_is_off && seconds == 0.0) && seconds < least)
    bad(uri, key + "=" + value + ": at least " + format_number(least) + " s" +
                 (zero_is_off ? " (or 0: off)" : "") + ", " + why_least);
  return std::chrono::milliseconds(static_cast<long long>(std::llround(seconds * 1000.0)));
}

// The rates a serial port's termios setting offers (Linux), the ones a frame's line can run at.
bool is_serial_rate(std::uint64_t baud) {
  for (const std::uint64_t rate :
       {50,     75,     110,     134,     150,     200,     300,     600,     1200,    1800,
        2400,   4800,   9600,    19200,   38400,   57600,   115200,  230400,  460800,  500000,
        576000, 921600, 1000000, 1152000, 1500000, 2000000, 2500000, 3000000, 3500000, 4000000})
    if (rate == baud) return true;
  return false;
}

void apply_option(const std::string& uri, WireUri& parsed, const std::string& key, const std::string& value) {
  std::uint64_t number = 0;
  if (key == "timeout") {
    parsed.options.io_timeout = duration_option(uri, key, value, 0.05, false, "the time a reply may take");
  } else if (key == "stall") {
    parsed.options.stream_timeout =
        duration_option(uri, key, value, 0.2, false, "longer than a slice of the stream (0.1 s)");
  } else if (key == "resume") {
    parsed.options.resume_within = duration_option(uri, key, value, 0.0, true, "");
  } else if (key == "connect") {
    parsed.connect_timeout = duration_option(uri, key, value, 0.05, false, "the time a connection may take");
  } else if (key == "watchdog") {
    // The host sends a heartbeat after 0.5 s without a line: a shorter watchdog holds the frame between them.
    parsed.options.frame_watchdog =
        static_cast<double>(
            duration_option(uri, key, value, 1.0, true, "twice the host's 0.5 s heartbeat").count()) /
        1000.0;
  } else if (key == "window") {
    if (!parse_unsigned(value, number) || number == 0 || number > 10000)
      bad(uri, "window: expected 1..10000");
    parsed.options.credit_window = static_cast<std::uint32_t>(number);
  } else if (parsed.kind == WireUri::Kind::serial && key == "baud") {
    if (!parse_unsigned(value, number) || !is_serial_rate(number))
      bad(uri, "baud=" + value +
                   ": expected a serial line rate such as 9600, 19200, 38400, 57600, 115200 or 921600");
    parsed.serial.baud = static_cast<unsigned>(number);
  } else if (parsed.kind == WireUri::Kind::serial && key == "parity") {
    if (value == "none")
      parsed.serial.parity = SerialSettings::Parity::none;
    else if (value == "even")
      parsed.serial.parity = SerialSettings::Parity::even;
    else if (value == "odd")
      parsed.serial.parity = SerialSettings::Parity::odd;
    else
      bad(uri, "parity: expected none, even or odd");
  } else if (parsed.kind == WireUri::Kind::serial && key == "flow") {
    if (value == "none")
      parsed.serial.flow = SerialSettings::FlowControl::none;
    else if (value == "software")
      parsed.serial.flow = SerialSettings::FlowControl::software;
    else if (value == "hardware")
      parsed.serial.flow = SerialSettings::FlowControl::hardware;
    else
      bad(uri, "flow: expected none, software or hardware");
  } else if (parsed.kind == WireUri::Kind::serial && key == "data") {
    // The protocol's lines are printable ASCII: a 5- or 6-bit line cannot carry them.
    if (!parse_unsigned(value, number) || number < 7 || number > 8)
      bad(uri, "data: expected 7 or 8 bits (the protocol's lines are 7-bit ASCII)");
    parsed.serial.data_bits = static_cast<unsigned>(number);
  } else if (parsed.kind == WireUri::Kind::serial && key == "stop") {
    if (value != "1" && value != "2") bad(uri, "stop: expected 1 or 2");
    parsed.serial.stop_bits = value == "2" ? 2 : 1;
  } else {
    bad(uri,
        "unknown option \"" + key + "\" (" +
            (parsed.kind == WireUri::Kind::serial
                 ? "serial: takes baud, parity, flow, data, stop, timeout, stall, watchdog, window, connect "
                   "and resume"
                 : "tcp:// takes timeout, stall, watchdog, window, connect and resume; the line settings "
                   "are serial:'s") +
            ")");
  }
}

}  // namespace

bool is_wire_uri(const std::string& uri) {
  return uri.starts_with("tcp://") || uri.starts_with("serial:");
}

WireUri parse_wire_uri(const std::string& uri) {
  WireUri parsed;
  const std::size_t question = uri.find('?');
  const std::string base = uri.substr(0, question);
  if (base.starts_with("tcp://")) {
    parsed.kind = WireUri::Kind::tcp;
    const std::string authority = base.substr(6);
    const std::size_t colon = authority.rfind(':');
    std::uint64_t port = 0;
    if (colon == std::string::npos || colon == 0 || !parse_unsigned(authority.substr(colon + 1), port) ||
        port == 0 || port > 65535)
      bad(uri, "expected tcp://HOST:PORT with a port in 1..65535");
    parsed.host = authority.substr(0, colon);
    if (!unbracket_host(parsed.host))
      bad(uri, "an IPv6 host goes in brackets before the port, as tcp://[::1]:5025");
    parsed.port = static_cast<std::uint16_t>(port);
  } else if (base.starts_with("serial:")) {
    parsed.kind = WireUri::Kind::serial;
    parsed.device = base.substr(7);
    if (parsed.device.empty()) bad(uri, "expected serial:DEVICE, e.g. serial:/dev/ttyUSB0?baud=115200");
  } else {
    bad(uri, "not a wire URI (tcp://HOST:PORT or serial:DEVICE)");
  }
  if (question == std::string::npos) return parsed;
  std::string query = uri.substr(question + 1);
  std::vector<std::string> given;
  std::size_t start = 0;
  while (start <= query.size()) {
    const std::size_t amp = query.find('&', start);
    const std::string item = query.substr(start, amp == std::string::npos ? std::string::npos : amp - start);
    const std::size_t equals = item.find('=');
    if (equals == std::string::npos || equals == 0) bad(uri, "option \"" + item + "\" is not KEY=VALUE");
    const std::string key = item.substr(0, equals);
    if (std::find(given.begin(), given.end(), key) != given.end()) bad(uri, key + " is given twice");
    given.push_back(key);
    apply_option(uri, parsed, key, item.substr(equals + 1));
    if (amp == std::string::npos) break;
    start = amp + 1;
  }
  return parsed;
}

std::unique_ptr<WirePress> open_wire_press(const std::string& uri) {
  const WireUri parsed = parse_wire_uri(uri);
  try {
    std::unique_ptr<ByteTransport> transport =
        parsed.kind == WireUri::Kind::tcp ? connect_tcp(parsed.host, parsed.port, parsed.connect_timeout)
                                          : open_serial(parsed.device, parsed.serial);
    WireOptions options = parsed.options;
    if (options.resume_within.count() > 0) {
      options.reconnect = [parsed]() -> std::unique_ptr<ByteTransport> {
        if (parsed.kind == WireUri::Kind::tcp)
          return connect_tcp(parsed.host, parsed.port, parsed.connect_timeout);
        return open_serial(parsed.device, parsed.serial);
      };
    }
    return std::make_unique<WirePress>(std::move(transport), options);
  } catch (const TransportError& error) {
    throw PressError(std::string("press ") + error.what());
  }
}

}  // namespace pressrig::wire
