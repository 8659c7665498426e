// Reads a whole text file (a protocol, a DEM scene) with a size cap, so that a device such as /dev/zero, or a
// multi-gigabyte file named by mistake, is refused instead of filling memory. Configuration time, any thread.
#pragma once

#include <cstddef>
#include <string>

namespace pressrig::protocol {

enum class TextFileProblem { none, directory, unreadable, read_error, too_large };

struct TextFile {
  std::string text;
  TextFileProblem problem = TextFileProblem::none;
};

TextFile read_text_file(const std::string& path, std::size_t max_bytes);
// What went wrong, for a message that has already named the file: "is a directory", "larger than 16 MiB ...".
std::string describe(TextFileProblem problem, std::size_t max_bytes);

}  // namespace pressrig::protocol
