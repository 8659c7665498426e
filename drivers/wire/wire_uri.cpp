#include "drivers/wire/wire_uri.hpp"

#include <cmath>

#include "drivers/wire/wire_text.hpp"

namespace pressrig::wire {

namespace {

[[noreturn]] void bad(const std::string& uri, const std::string& why) {
  throw PressError("press URI \"" + uri + "\": " + why);
}

std::chrono::milliseconds duration_option(const std::string& uri, const std::string& key,
                                          const std::string& value) {
  double seconds = 0.0;
  if (!parse_number(value, seconds) || !(seconds >= 0.0) || seconds > 86400.0)
    bad(uri, key + "=" + value + ": expected seconds between 0 and 86400");
  return std::chrono::milliseconds(static_cast<long long>(std::llround(seconds * 1000.0)));
}

void apply_option(const std::string& uri, WireUri& parsed, const std::string& key, const std::string& value) {
  std::uint64_t number = 0;
  if (key == "timeout") {
    parsed.options.io_timeout = duration_option(uri, key, value);
  } else if (key == "stall") {
    parsed.options.stream_timeout = duration_option(uri, key, value);
  } else if (key == "resume") {
    parsed.options.resume_within = duration_option(uri, key, value);
  } else if (key == "connect") {
    parsed.connect_timeout = duration_option(uri, key, value);
  } else if (key == "watchdog") {
    parsed.options.frame_watchdog = static_cast<double>(duration_option(uri, key, value).count()) / 1000.0;
  } else if (key == "window") {
    if (!parse_unsigned(value, number) || number == 0 || number > 10000)
      bad(uri, "window: expected 1..10000");
    parsed.options.credit_window = static_cast<std::uint32_t>(number);
  } else if (parsed.kind == WireUri::Kind::serial && key == "baud") {
    if (!parse_unsigned(value, number) || number < 50 || number > 4000000)
      bad(uri, "baud: expected 50..4000000");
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
    if (!parse_unsigned(value, number) || number < 5 || number > 8) bad(uri, "data: expected 5..8 bits");
    parsed.serial.data_bits = static_cast<unsigned>(number);
  } else if (parsed.kind == WireUri::Kind::serial && key == "stop") {
    if (value != "1" && value != "2") bad(uri, "stop: expected 1 or 2");
    parsed.serial.stop_bits = value == "2" ? 2 : 1;
  } else {
    bad(uri, "unknown option \"" + key + "\"");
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
  std::size_t start = 0;
  while (start <= query.size()) {
    const std::size_t amp = query.find('&', start);
    const std::string item = query.substr(start, amp == std::string::npos ? std::string::npos : amp - start);
    const std::size_t equals = item.find('=');
    if (equals == std::string::npos || equals == 0) bad(uri, "option \"" + item + "\" is not KEY=VALUE");
    apply_option(uri, parsed, item.substr(0, equals), item.substr(equals + 1));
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
