// Problems found in a protocol file, each located by file, line, column and JSON pointer.
//
// Built at load time on the loading thread; ProtocolError carries every problem found, not just the first,
// so an operator fixes a file in one pass.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace pressrig::protocol {

struct Diagnostic {
  std::string file;
  int line = 0;    // 1-based; 0 when the problem has no place in a file (e.g. a --set override)
  int column = 0;  // 1-based, in characters
  std::string pointer;  // RFC 6901 JSON pointer, "" for the whole document
  std::string message;
};

// "FILE:LINE:COL" ("FILE" when the line is 0: no place in the file)
std::string place(const std::string& file, int line, int column);

// "FILE:LINE:COL: /json/pointer: message"
std::string format(const Diagnostic&);
std::string format(const std::vector<Diagnostic>&);  // one per line

class ProtocolError : public std::runtime_error {
 public:
  explicit ProtocolError(std::vector<Diagnostic> diagnostics);
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

}  // namespace pressrig::protocol
