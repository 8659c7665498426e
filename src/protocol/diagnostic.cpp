#include "protocol/diagnostic.hpp"

#include "protocol/json_text.hpp"

namespace pressrig::protocol {

namespace {

// The pointer for a reader: each key cut as a quoted value is (a 3000-character key came back whole in the
// text, while --json keeps the exact pointer for a program to follow).
std::string shown_pointer(const std::string& pointer) {
  std::string shown;
  std::size_t start = 0;
  while (start < pointer.size()) {
    const std::size_t slash = pointer.find('/', start + 1);
    const std::size_t end = slash == std::string::npos ? pointer.size() : slash;
    shown += shortened(std::string_view(pointer).substr(start, end - start), 61);  // with its '/'
    start = end;
  }
  return displayable(shown);
}

}  // namespace

std::string place(const std::string& file, int line, int column) {
  return line > 0 ? file + ":" + std::to_string(line) + ":" + std::to_string(column) : file;
}

std::string format(const Diagnostic& d) {
  // The place may be a path or a flag as typed ("--set NAME"), as able to hold an escape sequence as a key.
  std::string out = displayable(place(d.file, d.line, d.column)) + ": ";
  // A pointer holds the keys as written, and a key may hold an escape sequence: on a terminal it would act.
  // (The messages quote what they repeat; displayable() here is for any that does not.)
  if (!d.pointer.empty()) out += shown_pointer(d.pointer) + ": ";
  out += displayable(d.message);
  return out;
}

std::string format(const std::vector<Diagnostic>& diagnostics) {
  std::string out;
  for (const auto& d : diagnostics) out += format(d) + "\n";
  return out;
}

ProtocolError::ProtocolError(std::vector<Diagnostic> diagnostics)
    : std::runtime_error(format(diagnostics)), diagnostics_(std::move(diagnostics)) {}

}  // namespace pressrig::protocol
