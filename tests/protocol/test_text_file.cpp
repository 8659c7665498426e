// Whole-file reads for protocols and scenes: the size cap, and what is reported when a read cannot be done.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "protocol/text_file.hpp"

namespace pressrig::protocol {
namespace {

std::string scratch(const std::string& name, std::size_t bytes) {
  const auto path = (std::filesystem::temp_directory_path() /
                     ("pressrig_text_file_" + std::to_string(::getpid()) + "_" + name))
                        .string();
  std::ofstream(path, std::ios::binary) << std::string(bytes, 'x');
  return path;
}

TEST(TextFile, ReadsAFileUpToTheCapWhole) {
  const auto path = scratch("at_cap", 200000);  // several read blocks
  const TextFile file = read_text_file(path, 200000);
  std::filesystem::remove(path);
  EXPECT_EQ(file.problem, TextFileProblem::none);
  EXPECT_EQ(file.text, std::string(200000, 'x'));
}

TEST(TextFile, RefusesOneByteOverTheCap) {
  const auto path = scratch("over_cap", 200001);
  const TextFile file = read_text_file(path, 200000);
  std::filesystem::remove(path);
  EXPECT_EQ(file.problem, TextFileProblem::too_large);
  EXPECT_TRUE(file.text.empty());
}

TEST(TextFile, ADeviceThatNeverEndsIsRefusedAtTheCap) {
  // /dev/zero reports no size and never ends: read whole, it filled memory at 200 MB/s
  const TextFile file = read_text_file("/dev/zero", std::size_t{1} << 20);
  EXPECT_EQ(file.problem, TextFileProblem::too_large);
  EXPECT_EQ(describe(file.problem, std::size_t{1} << 20), "more than 1 MiB (is this the right file?)");
  EXPECT_EQ(describe(file.problem, 200000), "more than 200000 bytes (is this the right file?)");
}

TEST(TextFile, NamesDirectoriesAndMissingFiles) {
  EXPECT_EQ(read_text_file(std::filesystem::temp_directory_path().string(), 1000).problem,
            TextFileProblem::directory);
  EXPECT_EQ(read_text_file("/nonexistent/pressrig/protocol.json", 1000).problem, TextFileProblem::unreadable);
}

}  // namespace
}  // namespace pressrig::protocol
