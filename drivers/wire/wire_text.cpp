#include "drivers/wire/wire_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>

namespace pressrig::wire {

std::string format_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char text[64];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

std::string seconds_text(std::int64_t milliseconds) {
  return format_number(static_cast<double>(milliseconds) / 1000.0) + " s";
}

std::string measured_seconds_text(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g s", seconds);
  return text;
}

bool parse_number(std::string_view text, double& value) {
  if (text.empty() || text.size() > 64) return false;
  if (text == "nan") {
    value = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (text == "inf" || text == "-inf") {
    value =
        text[0] == '-' ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
    return true;
  }
  // from_chars would also accept "infinity"/"nan(...)": only finite decimal numbers get this far.
  for (const char c : text)
    if (!((c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E')) return false;
  double parsed = 0.0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), parsed);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size() || !std::isfinite(parsed))
    return false;
  value = parsed;
  return true;
}

bool parse_unsigned(std::string_view text, std::uint64_t& value) {
  if (text.empty() || text.size() > 20) return false;
  std::uint64_t parsed = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), parsed);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) return false;
  value = parsed;
  return true;
}

bool parse_u32(std::string_view text, std::uint32_t& value) {
  std::uint64_t wide = 0;
  if (!parse_unsigned(text, wide) || wide > std::numeric_limits<std::uint32_t>::max()) return false;
  value = static_cast<std::uint32_t>(wide);
  return true;
}

namespace {
constexpr char hex[] = "0123456789ABCDEF";  // upper-case digits, for escape() and printable() alike
}  // namespace

std::string escape(std::string_view text) {
  if (text.empty()) return "-";
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    const bool plain = byte > 0x20 && byte < 0x7F && c != '%' && c != '*' && c != '=';
    if (plain && !(out.empty() && c == '-' && text.size() == 1)) {
      out.push_back(c);
    } else {
      out.push_back('%');
      out.push_back(hex[byte >> 4]);
      out.push_back(hex[byte & 0xF]);
    }
  }
  return out;
}

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte < 0x7F && c != '\\') {
      out.push_back(c);
    } else {
      out += "\\x";
      out.push_back(hex[byte >> 4]);
      out.push_back(hex[byte & 0xF]);
    }
  }
  return out;
}

bool unescape(std::string_view text, std::string& out) {
  out.clear();
  if (text == "-") return true;
  if (text.empty()) return false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      out.push_back(text[i]);
      continue;
    }
    if (i + 2 >= text.size()) return false;
    int value = 0;
    for (std::size_t k = i + 1; k <= i + 2; ++k) {
      const char c = text[k];
      int digit = -1;
      if (c >= '0' && c <= '9') digit = c - '0';
      if (c >= 'A' && c <= 'F') digit = c - 'A' + 10;
      if (digit < 0) return false;
      value = value * 16 + digit;
    }
    out.push_back(static_cast<char>(value));
    i += 2;
  }
  return true;
}

std::vector<std::string_view> split_tokens(std::string_view body) {
  std::vector<std::string_view> tokens;
  std::size_t start = 0;
  while (start <= body.size()) {
    const std::size_t space = body.find(' ', start);
    if (space == std::string_view::npos) {
      tokens.push_back(body.substr(start));
      break;
    }
    tokens.push_back(body.substr(start, space - start));
    start = space + 1;
  }
  return tokens;
}

bool split_field(std::string_view token, std::string_view& key, std::string_view& value) {
  const std::size_t equals = token.find('=');
  if (equals == std::string_view::npos || equals == 0) return false;
  key = token.substr(0, equals);
  value = token.substr(equals + 1);
  return true;
}

std::string tcp_uri(const std::string& host, std::uint16_t port) {
  const bool ipv6 = host.find(':') != std::string::npos;
  return "tcp://" + (ipv6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

bool unbracket_host(std::string& host) {
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  } else if (host.find(':') != std::string::npos) {
    return false;  // an IPv6 address without its brackets: tcp://2001:db8::1 had read as host 2001:db8:, port
                   // 1
  }
  return host.find_first_of("[]") == std::string::npos;
}

}  // namespace pressrig::wire
