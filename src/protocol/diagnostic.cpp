#include "protocol/diagnostic.hpp"

namespace pressrig::protocol {

std::string format(const Diagnostic& d) {
  std::string out = d.file;
  if (d.line > 0) out.append(":").append(std::to_string(d.line)).append(":").append(std::to_string(d.column));
  out += ": ";
  if (!d.pointer.empty()) out += d.pointer + ": ";
  out += d.message;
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
