#include "protocol/text_file.hpp"

#include <filesystem>
#include <fstream>

namespace pressrig::protocol {

TextFile read_text_file(const std::string& path, std::size_t max_bytes) {
  TextFile file;
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    file.problem = TextFileProblem::directory;
    return file;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    file.problem = TextFileProblem::unreadable;
    return file;
  }
  // In blocks, stopping one byte past the cap: the size a device reports (0 for /dev/zero) cannot be trusted.
  constexpr std::size_t block = 64 * 1024;
  while (in && file.text.size() <= max_bytes) {
    const std::size_t had = file.text.size();
    file.text.resize(had + block);
    in.read(file.text.data() + had, static_cast<std::streamsize>(block));
    file.text.resize(had + static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) {
    file.problem = TextFileProblem::read_error;
  } else if (file.text.size() > max_bytes) {
    file.problem = TextFileProblem::too_large;
  }
  if (file.problem != TextFileProblem::none) file.text.clear();
  return file;
}

std::string describe(TextFileProblem problem, std::size_t max_bytes) {
  switch (problem) {
    case TextFileProblem::none: return "read";
    case TextFileProblem::directory: return "is a directory";
    case TextFileProblem::unreadable: return "no such file or not readable";
    case TextFileProblem::read_error: return "read error";
    case TextFileProblem::too_large:
      return "more than " +
             (max_bytes >= (std::size_t{1} << 20) ? std::to_string(max_bytes >> 20) + " MiB"
                                                  : std::to_string(max_bytes) + " bytes") +
             " (is this the right file?)";
  }
  return "unknown problem";
}

}  // namespace pressrig::protocol
