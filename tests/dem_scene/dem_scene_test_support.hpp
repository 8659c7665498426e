// Helpers shared by the dem_scene tests: scratch files, running `pressrig dem` in-process and reading the
// run file back with the plain HDF5 API. Each test calls them from its own thread only.
#pragma once

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "record/h5_attributes.hpp"
#include "record/h5_handle.hpp"

namespace pressrig::dem_scene::testing {

// A directory unique to the running test, removed with the object.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("pressrig_dem_scene_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() { std::filesystem::remove_all(path_); }
  std::string write(const std::string& name, const std::string& text) const {
    const std::filesystem::path file = path_ / name;
    std::ofstream(file) << text;
    return file.string();
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

struct CommandResult {
  int code;
  std::string out;
  std::string err;
};

inline CommandResult run_dem(const cli::Args& args) {
  std::ostringstream out, err;
  const int code = cli::dem_command(args, out, err);
  return {code, out.str(), err.str()};
}

inline std::string scene_path(const std::string& name) {
  return std::string(PRESSRIG_DEM_SCENES_DIR) + "/" + name;
}

// Two grains closing at 9 m/s with dt = 1 t_R and an overlap limit of 1 %: each moves 0.45 % of its radius a
// step, within the half of that limit prepare_scene allows (initial_step_fraction), but the Hertz impact's
// deepest overlap is 1.2 % of the radius, so the run blows up within its 10 steps. (Until 2026-12-25 they
// closed at 100 m/s, 10 % of the radius in one step, which is now refused before the run.)
inline const std::string colliding_pair_scene = R"({
  "name": "colliding_pair",
  "particles": { "source": "list", "box": { "lo": ["-1 mm", "-1 mm", "-1 mm"], "hi": ["1 mm", "1 mm", "1 mm"] },
                 "grains": [ { "position": ["-0.10001 mm", 0, 0], "radius": "0.1 mm", "velocity": ["4.5 m/s", 0, 0] },
                             { "position": ["0.10001 mm", 0, 0], "radius": "0.1 mm", "velocity": ["-4.5 m/s", 0, 0] } ] },
  "periodic": [false, false, false],
  "time_step_rayleigh": 1.0,
  "steps": 10,
  "record": { "thermo_every": 1 },
  "stability": { "check_every": 1, "max_overlap_fraction": 0.01 }
})";

class RunFileReader {
 public:
  // `swmr`: as a reader of a file whose writer may still be running or was killed (its superblock still says
  // it is being written, which a plain open refuses).
  explicit RunFileReader(const std::string& path, bool swmr = false)
      : file_(H5Fopen(path.c_str(), swmr ? H5F_ACC_RDONLY | H5F_ACC_SWMR_READ : H5F_ACC_RDONLY, H5P_DEFAULT),
              H5Fclose) {}
  bool valid() const { return file_.valid(); }
  bool exists(const std::string& path) const { return H5Lexists(file_.get(), path.c_str(), H5P_DEFAULT) > 0; }

  std::map<std::string, std::string> root_attributes() const {
    return record::h5::read_attributes(file_.get(), "test");
  }
  std::map<std::string, std::string> attributes(const std::string& path) const {
    record::h5::Handle object(H5Oopen(file_.get(), path.c_str(), H5P_DEFAULT), H5Oclose);
    return record::h5::read_attributes(object.get(), path);
  }
  std::vector<hsize_t> shape(const std::string& path) const {
    record::h5::Handle dataset(H5Dopen2(file_.get(), path.c_str(), H5P_DEFAULT), H5Dclose);
    record::h5::Handle space(H5Dget_space(dataset.get()), H5Sclose);
    std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space.get())));
    H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    return dims;
  }
  template <class T>
  std::vector<T> read(const std::string& path, hid_t memory_type) const {
    record::h5::Handle dataset(H5Dopen2(file_.get(), path.c_str(), H5P_DEFAULT), H5Dclose);
    std::size_t n = 1;
    for (hsize_t d : shape(path)) n *= d;
    std::vector<T> values(n);
    if (n > 0) H5Dread(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    return values;
  }
  std::vector<double> doubles(const std::string& path) const { return read<double>(path, H5T_NATIVE_DOUBLE); }
  std::vector<std::uint64_t> uint64s(const std::string& path) const {
    return read<std::uint64_t>(path, H5T_NATIVE_UINT64);
  }
  std::vector<std::int64_t> int64s(const std::string& path) const {
    return read<std::int64_t>(path, H5T_NATIVE_INT64);
  }

 private:
  record::h5::Handle file_;
};

}  // namespace pressrig::dem_scene::testing
