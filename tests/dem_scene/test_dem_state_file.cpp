// The state file of a DEM run: a real state written and read back to the bit, and continued from the file
// with the bits of the run that never stopped; empty arrays and unusual numbers; walls alone; files that are
// not state files, are missing, or hold an array of the wrong shape or type, refused naming what is wrong; a
// write that fails leaves nothing behind; and `pressrig inspect` on a state file.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "cli/commands.hpp"
#include "cli/exit_codes.hpp"
#include "dem_scene/dem_run_file.hpp"
#include "dem_scene/dem_state_file.hpp"
#include "dem_scene_test_support.hpp"
#include "record/run_recorder.hpp"
#include "record/writer_lock.hpp"
#include "tests/dem/dem_test_scenes.hpp"
#include "tests/dem/expect_identical_grains.hpp"

namespace pressrig::dem_scene {
namespace {

using dem::DemState;
using dem::DemSystem;
using dem::Vec3;
using dem::testing::PlateScene;
using testing::RunFileReader;
using testing::ScratchDir;
namespace h5 = record::h5;

DemStateInfo plate_info() {
  return {"plate", std::string(64, 'a'), "pressrig 0.0-test", "2026-12-22T10:00:00Z", 5e-9, 600};
}

// The bits of each value, so that -0.0, NaN payloads and the last bit of every double count.
std::uint64_t bits(double x) {
  return std::bit_cast<std::uint64_t>(x);
}
std::array<std::uint64_t, 3> bits(const Vec3& v) {
  return {bits(v.x()), bits(v.y()), bits(v.z())};
}
std::array<std::uint64_t, 3> bits(const dem::TangentialHistory& h) {
  return bits(h.elastic_force);
}
auto bits(const dem::NeighbourEntry& e) {
  return std::make_tuple(bits(e.history), e.j, int{e.shift_code}, int{e.touching}, int{e.sliding});
}
template <typename T>
requires std::is_integral_v<T> std::int64_t bits(T x) {
  return static_cast<std::int64_t>(x);
}
template <typename T, std::size_t N>
std::array<T, N> bits(const std::array<T, N>& a) {
  return a;
}

// A failure names the first element that differs.
template <typename T>
void expect_same(const std::vector<T>& a, const std::vector<T>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (bits(a[i]) != bits(b[i])) {
      ADD_FAILURE() << what << " differs first at element " << i;
      return;
    }
}

void expect_same_walls(const std::vector<dem::Wall>& a, const std::vector<dem::Wall>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t w = 0; w < a.size(); ++w) {
    EXPECT_EQ(a[w].name, b[w].name) << "wall " << w;
    EXPECT_EQ(a[w].shape, b[w].shape) << "wall " << w;
    EXPECT_EQ(bits(a[w].point), bits(b[w].point)) << "wall " << w;
    EXPECT_EQ(bits(a[w].normal), bits(b[w].normal)) << "wall " << w;
    EXPECT_EQ(bits(a[w].radius), bits(b[w].radius)) << "wall " << w;
    EXPECT_EQ(bits(a[w].velocity), bits(b[w].velocity)) << "wall " << w;
  }
}

// Every array and field of the two states, to the bit.
void expect_same_states(const DemState& a, const DemState& b) {
  const auto& p = a.particles;
  const auto& q = b.particles;
  expect_same(p.position, q.position, "position");
  expect_same(p.velocity, q.velocity, "velocity");
  expect_same(p.angular_velocity, q.angular_velocity, "angular_velocity");
  expect_same(p.force, q.force, "force");
  expect_same(p.torque, q.torque, "torque");
  expect_same(p.radius, q.radius, "radius");
  expect_same(p.mass, q.mass, "mass");
  expect_same(p.inv_mass, q.inv_mass, "inv_mass");
  expect_same(p.inv_inertia, q.inv_inertia, "inv_inertia");
  expect_same(p.image, q.image, "image");
  expect_same(p.id, q.id, "id");
  EXPECT_EQ(bits(a.box.lo), bits(b.box.lo));
  EXPECT_EQ(bits(a.box.hi), bits(b.box.hi));
  EXPECT_EQ(a.box.periodic, b.box.periodic);
  expect_same_walls(a.walls, b.walls);
  ASSERT_EQ(a.wall_contacts.size(), b.wall_contacts.size());
  for (std::size_t w = 0; w < a.wall_contacts.size(); ++w) {
    const std::string wall = "wall " + std::to_string(w) + " ";
    expect_same(a.wall_contacts[w].touching, b.wall_contacts[w].touching, wall + "touching");
    expect_same(a.wall_contacts[w].sliding, b.wall_contacts[w].sliding, wall + "sliding");
    expect_same(a.wall_contacts[w].history, b.wall_contacts[w].history, wall + "history");
    expect_same(a.wall_contacts[w].force, b.wall_contacts[w].force, wall + "force");
    expect_same(a.wall_contacts[w].work, b.wall_contacts[w].work, wall + "work");
  }
  EXPECT_EQ(bits(a.clock.origin), bits(b.clock.origin));
  EXPECT_EQ(bits(a.clock.time_step), bits(b.clock.time_step));
  EXPECT_EQ(a.clock.steps, b.clock.steps);
  ASSERT_EQ(a.wall_tracks.size(), b.wall_tracks.size());
  for (std::size_t w = 0; w < a.wall_tracks.size(); ++w) {
    EXPECT_EQ(bits(a.wall_tracks[w].origin), bits(b.wall_tracks[w].origin)) << "wall " << w;
    EXPECT_EQ(bits(a.wall_tracks[w].velocity), bits(b.wall_tracks[w].velocity)) << "wall " << w;
    EXPECT_EQ(bits(a.wall_tracks[w].position()), bits(b.wall_tracks[w].position())) << "wall " << w;
    EXPECT_EQ(bits(a.wall_tracks[w].time_step), bits(b.wall_tracks[w].time_step)) << "wall " << w;
    EXPECT_EQ(a.wall_tracks[w].steps, b.wall_tracks[w].steps) << "wall " << w;
  }
  const auto& l = a.neighbours;
  const auto& m = b.neighbours;
  EXPECT_EQ(bits(l.skin), bits(m.skin));
  EXPECT_EQ(bits(l.reference_length), bits(m.reference_length));
  expect_same(l.offsets, m.offsets, "offsets");
  expect_same(l.entries, m.entries, "entries");
  expect_same(l.contact_force, m.contact_force, "contact_force");
  expect_same(l.pair_images, m.pair_images, "pair_images");
  expect_same(l.reference_positions, m.reference_positions, "reference_positions");
  EXPECT_EQ(bits(a.time), bits(b.time));
  EXPECT_EQ(a.steps, b.steps);
}

struct Contacts {
  std::size_t touching = 0, sliding = 0;
};

Contacts pair_contacts(const DemState& s) {
  Contacts c;
  for (const auto& e : s.neighbours.entries) {
    c.touching += e.touching;
    c.sliding += e.sliding;
  }
  return c;
}

Contacts wall_contacts(const DemState& s) {
  Contacts c;
  for (const auto& w : s.wall_contacts)
    for (std::size_t i = 0; i < w.touching.size(); ++i) {
      c.touching += w.touching[i];
      c.sliding += w.sliding[i];
    }
  return c;
}

// The plate scene's state after 600 steps, shared by the tests that only need a real state.
const DemState& plate_state() {
  static const DemState state = [] {
    DemSystem system = PlateScene().build(1);
    system.run(600);
    return system.state();
  }();
  return state;
}

std::string message_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const record::RecorderError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no RecorderError";
  return {};
}

bool exists(const std::string& path) {
  return std::filesystem::exists(path);
}

TEST(DemStateFile, AStateComesBackToTheBitAndContinuesTheRun) {
  ScratchDir dir;
  const std::string path = dir.file("state.h5");
  const PlateScene scene;
  DemSystem system = scene.build(2);
  system.run(600);
  const DemState saved = system.state();
  ASSERT_GT(pair_contacts(saved).touching, 50u);
  ASSERT_GT(pair_contacts(saved).sliding, 0u) << "the state should hold sliding grain contacts";
  ASSERT_GT(wall_contacts(saved).touching, 0u) << "and grains touching the walls";
  ASSERT_GT(wall_contacts(saved).sliding, 0u) << "sliding on them";

  write_dem_state_file(path, saved, plate_info());
  EXPECT_FALSE(exists(path + ".partial"));
  LoadedDemState read = read_dem_state_file(path);
  expect_same_states(saved, read.state);
  EXPECT_EQ(read.info.scene_name, "plate");
  EXPECT_EQ(read.info.scene_sha256, std::string(64, 'a'));
  EXPECT_EQ(read.info.software_version, "pressrig 0.0-test");
  EXPECT_EQ(read.info.written_time, "2026-12-22T10:00:00Z");
  EXPECT_EQ(bits(read.info.time_step), bits(5e-9));
  EXPECT_EQ(read.info.steps_done, 600u);

  DemSystem continued = scene.restore(std::move(read.state), 2);
  system.run(600);
  continued.run(600);
  EXPECT_GT(continued.neighbours().rebuild_count(), 0u) << "the continuation should cross a rebuild";
  dem::testing::expect_identical_grains(system, continued);
  expect_same_states(system.state(), continued.state());
}

TEST(DemStateFile, AStateWithoutWallsComesBackAndContinues) {
  ScratchDir dir;
  const std::string path = dir.file("gas.h5");
  const dem::Material glass;
  dem::ContactParameters parameters;
  parameters.friction = 0.3;
  const dem::ContactLaw law = dem::make_contact_law(glass, glass, parameters, "gas");
  dem::DemSettings settings;
  settings.time_step = 5e-9;
  settings.skin = 0.2e-4;
  dem::testing::RandomPackingSpec spec;
  spec.n = 100;
  auto [grains, box] = dem::testing::random_packing(spec, glass);
  DemSystem system(std::move(grains), box, {}, law, law, dem::GlobalDrag{}, settings);
  system.run(300);
  const DemState saved = system.state();
  ASSERT_GT(pair_contacts(saved).touching, 0u);

  write_dem_state_file(path, saved, plate_info());
  LoadedDemState read = read_dem_state_file(path);
  expect_same_states(saved, read.state);
  EXPECT_TRUE(read.state.walls.empty());
  EXPECT_TRUE(read_dem_state_walls(path).empty());
  DemSystem continued(std::move(read.state), law, law, dem::GlobalDrag{}, settings);
  system.run(300);
  continued.run(300);
  dem::testing::expect_identical_grains(system, continued);
}

// Signed zeros, subnormals, NaN payloads and extremes of every integer width; a list without entries; and a
// state without grains, whose every array is empty.
TEST(DemStateFile, UnusualNumbersAndEmptyArraysKeepTheirBits) {
  ScratchDir dir;
  DemState odd = plate_state();
  odd.particles.velocity[0] = Vec3(-0.0, std::numeric_limits<double>::denorm_min(), -1e308);
  odd.particles.torque[1].x() = std::bit_cast<double>(std::uint64_t{0x7ff800000000beefULL});
  odd.particles.id[2] = std::numeric_limits<std::int64_t>::min();
  odd.particles.image[3] = {std::numeric_limits<std::int32_t>::min(), -1,
                            std::numeric_limits<std::int32_t>::max()};
  odd.neighbours.offsets.assign(odd.particles.size() + 1, 0);
  odd.neighbours.entries.clear();
  odd.neighbours.contact_force.clear();
  odd.neighbours.pair_images.clear();
  write_dem_state_file(dir.file("odd.h5"), odd, plate_info());
  expect_same_states(odd, read_dem_state_file(dir.file("odd.h5")).state);

  DemState empty;
  empty.neighbours.offsets = {0};
  empty.walls.push_back(dem::Wall{});
  empty.wall_contacts.emplace_back();
  write_dem_state_file(dir.file("empty.h5"), empty, {});
  const LoadedDemState read = read_dem_state_file(dir.file("empty.h5"));
  EXPECT_EQ(read.state.particles.size(), 0u);
  expect_same_states(empty, read.state);
}

// What h5py users see: the groups and datasets with their shapes, types and units.
TEST(DemStateFile, TheLayoutIsTheDocumentedOne) {
  ScratchDir dir;
  const std::string path = dir.file("state.h5");
  const DemState& state = plate_state();
  write_dem_state_file(path, state, plate_info());
  const RunFileReader file(path);
  ASSERT_TRUE(file.valid());
  const auto root = file.root_attributes();
  EXPECT_EQ(root.at("format"), "pressrig-dem-state");
  EXPECT_EQ(root.at("format_version"), "1");
  EXPECT_EQ(root.at("grains"), "300");
  EXPECT_EQ(root.at("steps"), "600");
  const hsize_t n = 300, m = state.neighbours.entries.size();
  EXPECT_EQ(file.shape("/grains/position"), (std::vector<hsize_t>{n, 3}));
  EXPECT_EQ(file.shape("/grains/mass"), (std::vector<hsize_t>{n}));
  EXPECT_EQ(file.shape("/grains/image"), (std::vector<hsize_t>{n, 3}));
  EXPECT_EQ(file.shape("/neighbours/offsets"), (std::vector<hsize_t>{n + 1}));
  EXPECT_EQ(file.shape("/neighbours/j"), (std::vector<hsize_t>{m}));
  EXPECT_EQ(file.shape("/neighbours/pair_image"), (std::vector<hsize_t>{m, 3}));
  EXPECT_EQ(file.shape("/walls/1/spring_force"), (std::vector<hsize_t>{n, 3}));
  EXPECT_EQ(file.attributes("/walls/1").at("name"), "plate");
  EXPECT_EQ(file.attributes("/walls/1").at("shape"), "plane");
  EXPECT_EQ(file.attributes("/grains/torque").at("units"), "N m");
  EXPECT_EQ(file.attributes("/walls/0/work").at("units"), "J");
  EXPECT_EQ(file.attributes("/neighbours/contact_force").at("units"), "N");
  EXPECT_EQ(file.int64s("/grains/id"), state.particles.id);
  // every dataset says its units
  std::set<std::string> datasets;
  const h5::Handle raw(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  H5Ovisit(
      raw.get(), H5_INDEX_NAME, H5_ITER_INC,
      [](hid_t, const char* name, const H5O_info_t* info, void* out) {
        if (info->type == H5O_TYPE_DATASET) static_cast<std::set<std::string>*>(out)->insert(name);
        return 0;
      },
      &datasets);
  EXPECT_EQ(datasets.size(), 11u + 2 * 5 + 9);
  for (const std::string& name : datasets) EXPECT_EQ(file.attributes("/" + name).count("units"), 1u) << name;
}

TEST(DemStateFile, ReadDemStateWallsGivesTheWallsAlone) {
  ScratchDir dir;
  const std::string path = dir.file("state.h5");
  write_dem_state_file(path, plate_state(), plate_info());
  DemState cup = plate_state();
  dem::Wall& wall = cup.walls[1];
  wall.shape = dem::WallShape::cylinder;
  wall.name = "cup wall \xc3\xbc";
  wall.point = Vec3(1e-3, 2e-3, 0.1 / 3.0);
  wall.normal = Vec3(0.0, -0.0, 1.0);
  wall.radius = 1.5e-3 / 7.0;
  wall.velocity = Vec3(1e-3, -2e-3, 0.05 / 3.0);
  write_dem_state_file(path, cup, plate_info());  // replaces the first
  const std::vector<dem::Wall> walls = read_dem_state_walls(path);
  ASSERT_EQ(walls.size(), 2u);
  EXPECT_EQ(walls[0].name, "floor");
  EXPECT_EQ(walls[1].shape, dem::WallShape::cylinder);
  expect_same_walls(cup.walls, walls);
}

TEST(DemStateFile, FilesThatAreNoStateFilesAreRefusedAsWhatTheyAre) {
  ScratchDir dir;
  const std::string run = dir.file("run.h5");
  {
    DemRunFile file(run, DemRunInfo{"gas", "gas.json", "{}", "", "test", "2026-12-22T00:00:00Z", 60, 1e-8,
                                    1e-7, 10, 1, "", "", "", 0});
    file.finish(dem::SceneResult{}, end_completed, "2026-12-22T00:00:01Z");
  }
  for (const auto& read : std::vector<std::function<void()>>{[&] { read_dem_state_file(run); },
                                                             [&] { read_dem_state_walls(run); }}) {
    const std::string message = message_of(read);
    EXPECT_NE(message.find("DEM state file " + run + ": this is a DEM run file (format 'pressrig-dem-run')"),
              std::string::npos)
        << message;
    EXPECT_NE(message.find("pressrig dem SCENE.json --state-out STATE.h5"), std::string::npos) << message;
  }
  const std::string press = dir.file("press.h5");
  const std::string plain = dir.file("plain.h5");
  {
    const h5::Handle file(H5Fcreate(press.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    h5::write_string_attribute(file.get(), "format", "pressrig-run", "test");
    const h5::Handle other(H5Fcreate(plain.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  }
  EXPECT_NE(message_of([&] { read_dem_state_file(press); }).find("a press run file (format 'pressrig-run')"),
            std::string::npos);
  EXPECT_NE(message_of([&] { read_dem_state_file(plain); }).find("without a pressrig format attribute"),
            std::string::npos);
}

TEST(DemStateFile, AMissingFileIsSaidToBeMissing) {
  ScratchDir dir;
  const std::string path = dir.file("none.h5");
  EXPECT_EQ(message_of([&] { read_dem_state_file(path); }), "DEM state file " + path + ": no such file");
  EXPECT_EQ(message_of([&] { read_dem_state_walls(path); }), "DEM state file " + path + ": no such file");
}

// Replaces dataset `name` of the file with an empty one of `type` and `dims` (none: removes it).
void replace_dataset(const std::string& path, const std::string& name, hid_t type, std::vector<hsize_t> dims,
                     bool chunked = false) {
  const h5::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  ASSERT_TRUE(file.valid());
  ASSERT_GE(H5Ldelete(file.get(), name.c_str(), H5P_DEFAULT), 0) << name;
  if (dims.empty()) return;
  const h5::Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  const h5::Handle create(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  std::vector<hsize_t> chunk(dims.size(), 1);
  if (chunked) H5Pset_chunk(create.get(), static_cast<int>(chunk.size()), chunk.data());
  const h5::Handle dataset(
      H5Dcreate2(file.get(), name.c_str(), type, space.get(), H5P_DEFAULT, create.get(), H5P_DEFAULT),
      H5Dclose);
  ASSERT_TRUE(dataset.valid()) << name;
}

TEST(DemStateFile, AnArrayOfTheWrongShapeOrTypeIsRefusedNamingIt) {
  ScratchDir dir;
  const std::string path = dir.file("state.h5");
  const hsize_t n = 300, m = plate_state().neighbours.entries.size();
  const std::string context = "DEM state file " + path + ": ";
  struct Damage {
    std::string dataset;
    hid_t type;
    std::vector<hsize_t> dims;
    std::string message;
  };
  const std::vector<Damage> damages{
      {"/neighbours/j",
       H5T_STD_I32LE,
       {m - 3},
       "/neighbours/j has " + std::to_string(m - 3) + " rows, the list's offsets end at " +
           std::to_string(m)},
      {"/grains/mass", H5T_IEEE_F64LE, {n - 1}, "/grains/mass has 299 rows, the state has 300 grains"},
      {"/walls/1/work", H5T_IEEE_F64LE, {n + 1}, "/walls/1/work has 301 rows, the state has 300 grains"},
      {"/neighbours/offsets",
       H5T_STD_U64LE,
       {n},
       "/neighbours/offsets has 300 rows, one more than the state's 300 grains"},
      {"/grains/position", H5T_IEEE_F64LE, {n, 2}, "/grains/position has shape 300 x 2, not rows x 3"},
      {"/grains/radius", H5T_IEEE_F64LE, {n, 1}, "/grains/radius has shape 300 x 1, not rows"},
      {"/grains/velocity", H5T_IEEE_F32LE, {n, 3}, "/grains/velocity holds 32-bit floats, not 64-bit floats"},
      {"/neighbours/pair_image",
       H5T_STD_I32LE,
       {m, 3},
       "/neighbours/pair_image holds 32-bit signed integers, not 16-bit signed integers"},
      {"/neighbours/contact_force", H5T_IEEE_F64LE, {}, "damaged file: no dataset /neighbours/contact_force"},
  };
  for (const Damage& damage : damages) {
    write_dem_state_file(path, plate_state(), plate_info());
    replace_dataset(path, damage.dataset, damage.type, damage.dims);
    EXPECT_EQ(message_of([&] { read_dem_state_file(path); }), context + damage.message);
  }
  // a damaged extent claiming far more rows than the file holds is refused before anything is allocated
  write_dem_state_file(path, plate_state(), plate_info());
  const hsize_t huge = hsize_t{1} << 40;
  replace_dataset(path, "/grains/id", H5T_STD_I64LE, {huge}, true);
  {
    const h5::Handle file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    const h5::Handle grains(H5Aopen(file.get(), "grains", H5P_DEFAULT), H5Aclose);
    ASSERT_GE(H5Awrite(grains.get(), H5T_NATIVE_HSIZE, &huge), 0);
  }
  const std::string message = message_of([&] { read_dem_state_file(path); });
  EXPECT_NE(message.find(context + "/grains/id: declares 1099511627776 rows, more than the file's"),
            std::string::npos)
      << message;
}

TEST(DemStateFile, AWriteThatFailsThrowsAndLeavesNoFile) {
  ScratchDir dir;
  // the directory is a file: nothing can be created
  const std::string blocked = dir.write("not_a_directory", "x") + "/state.h5";
  EXPECT_EQ(message_of([&] { write_dem_state_file(blocked, plate_state(), plate_info()); }),
            "DEM state file " + blocked + ": cannot create the file: Not a directory");
  // the partial file is written, then cannot take the name (a directory is in the way): it is removed
  const std::string taken = dir.file("taken.h5");
  std::filesystem::create_directory(taken);
  const std::string message = message_of([&] { write_dem_state_file(taken, plate_state(), plate_info()); });
  EXPECT_NE(message.find("DEM state file " + taken + ": cannot rename " + taken + ".partial onto it: "),
            std::string::npos)
      << message;
  EXPECT_FALSE(exists(taken + ".partial"));
  EXPECT_TRUE(std::filesystem::is_directory(taken));

  // a disk that fills up mid-write (the file size capped, in a child process)
  const std::string full = dir.file("full.h5");
  const std::string message_path = dir.file("message.txt");
  const DemState& state = plate_state();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    signal(SIGXFSZ, SIG_IGN);  // writes past the cap fail with EFBIG instead of ending the process
    const rlimit cap{32 << 10, RLIM_INFINITY};
    setrlimit(RLIMIT_FSIZE, &cap);
    try {
      write_dem_state_file(full, state, plate_info());
    } catch (const record::RecorderError& e) {
      std::ofstream(message_path) << e.what();
      _exit(0);
    }
    _exit(1);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the write should have thrown";
  std::ostringstream written;
  written << std::ifstream(message_path).rdbuf();
  EXPECT_NE(written.str().find("DEM state file " + full + ": "), std::string::npos) << written.str();
  EXPECT_NE(written.str().find("File too large"), std::string::npos) << written.str();
  EXPECT_FALSE(exists(full));
  EXPECT_FALSE(exists(full + ".partial"));
}

// A writer that took the path after the run's check (another run started onto it meanwhile) keeps its file:
// the state is not renamed over it.
TEST(DemStateFile, AFileAnotherWriterHoldsIsNotReplaced) {
  ScratchDir dir;
  const std::string busy = dir.file("busy.h5");
  const record::WriterLock other = record::WriterLock::acquire(busy, "the other run");
  const std::string message = message_of([&] { write_dem_state_file(busy, plate_state(), plate_info()); });
  EXPECT_EQ(message,
            "DEM state file " + busy +
                ": another pressrig run is writing it (write to a new file, or wait until that run has "
                "ended)");
  EXPECT_TRUE(other.names_the_file_at(busy));
  EXPECT_FALSE(exists(busy + ".partial"));
}

TEST(DemStateFile, InspectSummarisesAStateFile) {
  ScratchDir dir;
  const std::string path = dir.file("state.h5");
  const DemState& state = plate_state();
  write_dem_state_file(path, state, plate_info());
  const Contacts pairs = pair_contacts(state);
  std::ostringstream text, err;
  ASSERT_EQ(cli::inspect_command({path}, text, err), cli::exit_ok) << err.str();
  for (const std::string& line : std::vector<std::string>{
           "state file      " + path, "DEM scene       plate", "software        pressrig 0.0-test",
           "written         2026-12-22T10:00:00Z", "time step       5e-09 s", "after 600 steps",
           "grains          300",
           "neighbours      " + std::to_string(state.neighbours.entries.size()) + " entries",
           "contacts        " + std::to_string(pairs.touching) + " touching grain pairs, " +
               std::to_string(pairs.sliding) + " sliding",
           "periodic in x, y, bounded in z", "walls           2", "  floor: plane at", "  plate: plane at",
           "velocity (0, 0, -0.05) m/s"})
    EXPECT_NE(text.str().find(line), std::string::npos) << line << " in:\n" << text.str();

  std::ostringstream json;
  ASSERT_EQ(cli::inspect_command({path, "--json"}, json, err), cli::exit_ok) << err.str();
  const auto report = nlohmann::json::parse(json.str());
  EXPECT_EQ(report.at("format"), "pressrig-dem-state");
  EXPECT_EQ(report.at("scene_name"), "plate");
  EXPECT_EQ(report.at("steps_done"), 600);
  EXPECT_EQ(report.at("steps"), state.steps);
  EXPECT_EQ(report.at("time").get<double>(), state.time);
  EXPECT_EQ(report.at("grains"), 300);
  EXPECT_EQ(report.at("neighbours").at("entries"), state.neighbours.entries.size());
  EXPECT_EQ(report.at("neighbours").at("touching"), pairs.touching);
  EXPECT_EQ(report.at("neighbours").at("sliding"), pairs.sliding);
  EXPECT_EQ(report.at("box").at("periodic"), (std::vector<bool>{true, true, false}));
  EXPECT_EQ(report.at("box").at("hi").at(2).get<double>(), state.box.hi.z());
  ASSERT_EQ(report.at("walls").size(), 2u);
  EXPECT_EQ(report.at("walls").at(1).at("name"), "plate");
  EXPECT_EQ(report.at("walls").at(1).at("velocity").at(2).get<double>(), -0.05);
  EXPECT_EQ(report.at("walls").at(1).at("point").at(2).get<double>(), state.walls[1].point.z());
  std::size_t plate_touching = 0;
  for (const auto t : state.wall_contacts[1].touching) plate_touching += t;
  EXPECT_EQ(report.at("walls").at(1).at("touching"), plate_touching);

  // a damaged state is refused as a run would refuse it, with exit code 5
  replace_dataset(path, "/neighbours/j", H5T_STD_I32LE, {3});
  std::ostringstream damaged, damaged_err;
  EXPECT_EQ(cli::inspect_command({path}, damaged, damaged_err), cli::exit_io_error);
  EXPECT_NE(damaged_err.str().find("/neighbours/j has 3 rows"), std::string::npos) << damaged_err.str();
}

}  // namespace
}  // namespace pressrig::dem_scene
