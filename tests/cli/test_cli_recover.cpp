// End-to-end: `pressrig recover` on the file of a run that was killed, as an operator meets it after a crash.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

#include "cli_fixture.hpp"
#include "record/run_file.hpp"
#include "subprocess.hpp"

namespace pressrig {
namespace {

namespace fs = std::filesystem;
using test::run_process;

const std::string& exe = test::pressrig_exe;
const std::string& source_dir = test::pressrig_source_dir;
const std::string long_hold = source_dir + "/tests/cli/protocols/long-hold.json";

using RecoverTest = test::CliDirectoryTest;

// How HDFView, MATLAB's h5read and h5py's default open a file: read-only, without SWMR. Every value of
// /data/time is read, not only the dataset's shape (which a file cut short still gives); nullopt when the
// file or the read is refused.
std::optional<std::vector<double>> time_read_without_swmr(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) return std::nullopt;
  std::optional<std::vector<double>> values;
  if (const hid_t dataset = H5Dopen2(file, "/data/time", H5P_DEFAULT); dataset >= 0) {
    const hid_t space = H5Dget_space(dataset);
    hsize_t rows = 0;
    H5Sget_simple_extent_dims(space, &rows, nullptr);
    std::vector<double> read(rows);
    if (H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, read.data()) >= 0)
      values = std::move(read);
    H5Sclose(space);
    H5Dclose(dataset);
  }
  H5Fclose(file);
  H5Eclear2(H5E_DEFAULT);
  return values;
}

// A run killed (SIGKILL: no safe ending, no finished file) well into its hold.
void kill_a_run_writing(const std::string& file) {
  const auto killed = run_process(exe, {"run", long_hold, "--speed", "20x", "--out", file}, SIGKILL,
                                  "stage 2/2", std::chrono::milliseconds(700));
  ASSERT_EQ(killed.signal, SIGKILL) << killed.out << killed.err;
}

// The file of a killed run is refused by readers that open without SWMR ("file is already open for write").
// `recover` makes every reader open it, and every sample it held stays: clearing the flag alone (a plain
// read-write open and close) cut the file to where its SWMR writing began, 20 kB of 1 MB, every sample lost.
TEST_F(RecoverTest, AKilledRunsFileOpensInEveryReaderAfterRecoverWithEverySampleKept) {
  const std::string file = out("killed.h5");
  kill_a_run_writing(file);
  ASSERT_FALSE(time_read_without_swmr(file)) << "the killed run's file opened without SWMR: nothing to test";
  const auto before = record::RunFile::open(file);  // pressrig's reader opens with SWMR
  ASSERT_GT(before.samples().size(), 100u);
  const auto size_before = fs::file_size(file);
  const auto inspected = run_process(exe, {"inspect", file});
  EXPECT_NE(inspected.err.find("until `pressrig recover " + file + "` clears the flag its writer left"),
            std::string::npos)
      << inspected.err;

  const auto recovered = run_process(exe, {"recover", file});
  EXPECT_EQ(recovered.exit_code, 0) << recovered.err;
  EXPECT_NE(recovered.out.find(file + ": cleared the open-for-write flag its writer left"), std::string::npos)
      << recovered.out;
  const auto plain = time_read_without_swmr(file);
  ASSERT_TRUE(plain) << "still refused without SWMR after recover";
  EXPECT_EQ(*plain, before.samples().time);
  EXPECT_EQ(fs::file_size(file), size_before);
  const auto after = record::RunFile::open(file);
  EXPECT_EQ(after.samples().load, before.samples().load);
  EXPECT_EQ(after.events().size(), before.events().size());
  EXPECT_EQ(after.attribute("end_status"), "running");  // what happened is not rewritten
  const auto inspected_after = run_process(exe, {"inspect", file});
  EXPECT_EQ(inspected_after.exit_code, 0) << inspected_after.err;
  EXPECT_NE(inspected_after.err.find("is an interrupted run"), std::string::npos) << inspected_after.err;
  EXPECT_EQ(inspected_after.err.find("pressrig recover"), std::string::npos) << inspected_after.err;

  const auto again = run_process(exe, {"recover", file});
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("no open-for-write flag to clear"), std::string::npos) << again.out;
}

// A DEM run's file is an HDF5 file written the same way.
TEST_F(RecoverTest, AKilledDemRunsFileOpensWithoutSwmrAfterRecover) {
  const std::string scene = out("endless.json"), file = out("dem.h5");
  std::ofstream(scene) << R"({
  "name": "endless_gas",
  "particles": { "source": "random_gas", "count": 60, "volume_fraction": 0.3, "radius": "0.1 mm", "speed": 2.0 },
  "steps": 2000000000,
  "record": { "thermo_every": 100 }
})";
  const auto killed =
      run_process(exe, {"dem", scene, "--out", file}, SIGKILL, "", std::chrono::milliseconds(1500));
  ASSERT_EQ(killed.signal, SIGKILL) << killed.out << killed.err;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const auto opens = [&] {
    const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f >= 0) H5Fclose(f);
    H5Eclear2(H5E_DEFAULT);
    return f >= 0;
  };
  ASSERT_FALSE(opens());
  const auto size_before = fs::file_size(file);
  EXPECT_EQ(run_process(exe, {"recover", file}).exit_code, 0);
  EXPECT_TRUE(opens());
  EXPECT_EQ(fs::file_size(file), size_before);
  const auto inspected = run_process(exe, {"inspect", file});
  EXPECT_EQ(inspected.exit_code, 0) << inspected.err;
  EXPECT_NE(inspected.err.find("is an interrupted run"), std::string::npos) << inspected.err;
}

// Under a live writer the flag is the writer's own: recover must leave it, and the run must go on to its end.
// A viewer's open file (HDF5's lock) is refused, and a file that is no HDF5 file is named as such.
TEST_F(RecoverTest, ALiveRunAViewedFileAndWhatIsNoRunFileAreRefused) {
  const std::string live = out("live.h5");
  const auto during =
      run_process("/bin/bash", {"-c", "'" + exe + "' run '" + long_hold + "' --speed 20x --quiet --out '" +
                                          live + "' & sleep 1.5; '" + exe + "' recover '" + live +
                                          "'; echo \"recover=$?\"; kill -INT $!; wait $!"});
  EXPECT_NE(during.out.find("recover=5"), std::string::npos) << during.out << during.err;
  EXPECT_NE(during.err.find("is still being recorded"), std::string::npos) << during.err;
  EXPECT_EQ(record::RunFile::open(live).attribute("end_status"), "aborted");
  EXPECT_TRUE(time_read_without_swmr(live)) << "the live run's file was left unfinished";

  const std::string viewed = out("viewed.h5");
  kill_a_run_writing(viewed);
  const auto size_before = fs::file_size(viewed);
  const int viewer = ::open(viewed.c_str(), O_RDONLY | O_CLOEXEC);
  ASSERT_GE(viewer, 0);
  ASSERT_EQ(::flock(viewer, LOCK_SH | LOCK_NB), 0);
  const auto refused = run_process(exe, {"recover", viewed});
  ::close(viewer);
  EXPECT_EQ(refused.exit_code, 5) << refused.out << refused.err;
  EXPECT_NE(refused.err.find("cannot clear the open-for-write flag: another program has it open"),
            std::string::npos)
      << refused.err;
  EXPECT_EQ(fs::file_size(viewed), size_before);
  EXPECT_FALSE(time_read_without_swmr(viewed));

  std::ofstream(out("notes.h5")) << "not an HDF5 file\n";
  const auto foreign = run_process(exe, {"recover", out("notes.h5")});
  EXPECT_EQ(foreign.exit_code, 5);
  EXPECT_NE(foreign.err.find("not an HDF5 file pressrig wrote"), std::string::npos) << foreign.err;
  const auto missing = run_process(exe, {"recover", out("missing.h5")});
  EXPECT_EQ(missing.exit_code, 5);
  EXPECT_NE(missing.err.find("no such file"), std::string::npos) << missing.err;
  EXPECT_EQ(run_process(exe, {"recover"}).exit_code, 64);
  EXPECT_EQ(run_process(exe, {"recover", viewed, live}).exit_code, 64);
  EXPECT_EQ(run_process(exe, {"recover", "--bogus", viewed}).exit_code, 64);
  EXPECT_EQ(run_process(exe, {"recover", "--help"}).exit_code, 0);
}

// An HDF5 file whose writer died with it open, written by a child process that exits without closing it:
// in SWMR mode or not. Not a pressrig run's.
void leave_open_by_a_dead_writer(const std::string& path, bool swmr) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const hid_t access = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_libver_bounds(access, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access);
    const bool written =
        file >= 0 && (!swmr || H5Fstart_swmr_write(file) >= 0) && H5Fflush(file, H5F_SCOPE_GLOBAL) >= 0;
    ::_exit(written ? 0 : 1);  // no close: the marks stay, as a killed writer leaves them
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the dead writer could not write " << path;
}

// recover clears only what a SWMR writer of pressrig's left: another writer's mark may guard a file it left
// half written (a foreign file cleared so read "internal error" in h5dump), and a foreign SWMR file is not
// pressrig's to change.
TEST_F(RecoverTest, AMarkThatIsNotAPressrigSwmrWritersIsLeftAlone) {
  const std::string plain = out("plain.h5"), foreign = out("foreign.h5");
  leave_open_by_a_dead_writer(plain, false);
  leave_open_by_a_dead_writer(foreign, true);
  const auto not_swmr = run_process(exe, {"recover", plain});
  EXPECT_EQ(not_swmr.exit_code, 5) << not_swmr.out;
  EXPECT_NE(not_swmr.err.find("left open by a writer that was not writing in SWMR mode"), std::string::npos)
      << not_swmr.err;
  const auto not_ours = run_process(exe, {"recover", foreign});
  EXPECT_EQ(not_ours.exit_code, 5) << not_ours.out;
  EXPECT_NE(not_ours.err.find("not the file of a pressrig run (format '')"), std::string::npos)
      << not_ours.err;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  for (const std::string& path : {plain, foreign}) {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    EXPECT_LT(file, 0) << path << ": its mark was cleared";
    if (file >= 0) H5Fclose(file);
  }
  H5Eclear2(H5E_DEFAULT);
}

}  // namespace
}  // namespace pressrig
