#include "protocol/diagnostic.hpp"

#include "protocol/json_text.hpp"

namespace pressrig::protocol {

std::string place(const std::string& file, int line, int column) {
  return line > 0 ? file + ":" + std::to_string(line) + ":" + std::to_string(column) : file;
}

std::string format(const Diagnostic& d) {
  // The place may be a path or a flag as typed ("--set NAME"), as able to hold an escape sequence as a key.
  std::string out = displayable(place(d.file, d.line, d.column)) + ": ";
  // A pointer holds the keys as written, and a key may hold an escape sequence: on a terminal it would act.
  // (The messages quote what they repeat; displayable() here is for any that does not.)
  if (!d.pointer.empty()) out += displayable(d.pointer) + ": ";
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
