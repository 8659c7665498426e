// The CLI tests' fixture: a fresh scratch directory per test, named after the test and removed after it, for
// the files the pressrig executable writes. Constructed and destroyed by GoogleTest on the test's thread.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace pressrig::test {

// The executable under test and the source tree, as the build gives them.
inline const std::string pressrig_exe = PRESSRIG_EXE;
inline const std::string pressrig_source_dir = PRESSRIG_SOURCE_DIR;

struct CliDirectoryTest : ::testing::Test {
  std::filesystem::path dir;
  void SetUp() override {
    dir = std::filesystem::temp_directory_path() /
          ("pressrig-cli-" + std::to_string(::getpid()) + "-" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  void TearDown() override { std::filesystem::remove_all(dir); }
  std::string out(const std::string& name) const { return (dir / name).string(); }
};

}  // namespace pressrig::test
