// Field-level text of the wire protocol: numbers that round-trip bit for bit, percent-escaped strings,
// tokens.
//
// Standard library only; pure functions, no state, nothing throws: parsers return false on anything they do
// not accept in full (junk, out of range, empty).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace pressrig::wire {

// Shortest decimal text that reads back to the same double ("nan", "inf", "-inf" for the specials).
std::string format_number(double value);
// A timeout for a message, in the seconds the press URI's options give it in: 2000 ms -> "2 s".
std::string seconds_text(std::int64_t milliseconds);
// A measured host time for a person, three digits: "2 s", not the round-trip "2.000239804998273 s".
std::string measured_seconds_text(double seconds);

// "tcp://HOST:PORT", the host in brackets when it is an IPv6 address (RFC 3986): what parse_wire_uri reads
// back, so that `pressrig sim` prints a URI `pressrig run --press` takes.
std::string tcp_uri(const std::string& host, std::uint16_t port);
// The HOST of a tcp://HOST:PORT as written, made the address: an IPv6 one loses its brackets. False when a
// bracket stands anywhere else, or a host without brackets holds a ':' (an IPv6 address not bracketed).
bool unbracket_host(std::string& host);

bool parse_number(std::string_view text, double& value);
bool parse_unsigned(std::string_view text, std::uint64_t& value);
bool parse_u32(std::string_view text, std::uint32_t& value);

// Percent-escapes every byte that is not printable, and ' ', '%', '*', '='; "-" stands for the empty string.
std::string escape(std::string_view text);
bool unescape(std::string_view text, std::string& out);

// The frame's free text as it may be shown and filed: printable ASCII kept, every other byte (control
// characters, escape sequences, bytes that are not UTF-8 text) written as \xNN, so that nothing a press
// sends can drive the operator's terminal or put invalid UTF-8 into a run file's strings.
std::string printable(std::string_view text);

// Splits a body on single spaces; empty tokens (double spaces) are kept so the decoder can reject them.
std::vector<std::string_view> split_tokens(std::string_view body);

// "key=value" -> key, value; false without '='.
bool split_field(std::string_view token, std::string_view& key, std::string_view& value);

}  // namespace pressrig::wire
