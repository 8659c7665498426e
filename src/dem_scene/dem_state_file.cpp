// Layout of a state file (format "pressrig-dem-state", format_version 1). Every number is stored in its
// in-memory width (float64 little-endian, integers as below), so that reading gives back the bits written.
// Datasets are contiguous and uncompressed (a million-grain state of the LAMMPS packing is about 450 MB,
// written at disk speed); every dataset has a `units` attribute ("1" where dimensionless). n = grains, m =
// neighbour-list entries. Written whole as PATH.partial (plain HDF5, latest format, not SWMR), synced to the
// disk and renamed onto PATH; a failed write removes the partial file.
//
// / (root) attributes
//   format            string   "pressrig-dem-state"
//   format_version    int64    1
//   scene_name        string   the scene whose run saved the state
//   scene_sha256      string   of that scene file
//   software_version  string   the pressrig that wrote it
//   written_time      string   ISO 8601 UTC
//   time_step         float64  [s], the saving run's
//   steps_done        uint64   the saving run's steps
//   time              float64  [s], the state's, since its system was first built
//   time_reckoned_from, time_reckoned_time_step (float64, [s]), time_reckoned_steps (uint64): time is
//                     reckoned_from + steps dt since the time step last changed (dem::TimeTrack)
//   steps             uint64   the state's steps since then
//   grains            uint64   n
// /grains             datasets, one row per grain, in the system's order
//   id                int64    (n)      caller's identifier            "1"
//   position          float64  (n, 3)   wrapped into the box at the last list rebuild  "m"
//   velocity          float64  (n, 3)   "m/s"
//   angular_velocity  float64  (n, 3)   "rad/s"
//   force             float64  (n, 3)   of the last evaluation         "N"
//   torque            float64  (n, 3)   "N m"
//   radius            float64  (n)      "m"
//   mass              float64  (n)      "kg"
//   inv_mass          float64  (n)      "1/kg"
//   inv_inertia       float64  (n)      "1/(kg m^2)"
//   image             int32    (n, 3)   periodic images crossed        "1"
// /box                attributes
//   lo, hi            float64  (3)      [m]
//   periodic          uint8    (3)      1 where the axis is periodic
// /walls              one group per wall, named by its index "0", "1", ... in the walls' order, and nothing
//                     else (h5py lists members by name, "10" before "2": take them by index)
//   /walls/<k>        attributes: name (string), shape (string "plane" or "cylinder"), point (float64 (3),
//                     [m]), normal (float64 (3), unit), radius (float64, [m], cylinders), velocity (float64
//                     (3), [m/s]); once its system has run, how its position is reckoned (dem::WallTrack:
//                     reckoned_from float64 (3) [m], reckoned_velocity float64 (3) [m/s], reckoned_time_step
//                     float64 [s], reckoned_steps uint64: the wall is at reckoned_from + (steps dt) v,
//                     however a run is split); datasets, the wall's contact with each grain:
//     touching        uint8    (n)      in contact at the last evaluation  "1"
//     sliding         uint8    (n)      ... with its Coulomb cap active    "1"
//     spring_force    float64  (n, 3)   Mindlin spring (tangential history) "N"
//     force           float64  (n, 3)   of the wall on the grain           "N"
//     work            float64  (n)      done by the wall on the grain since the start  "J"
// /neighbours         the half list as it stands; attributes skin (float64, [m]) and reference_length
//                     (float64 (3), [m], box lengths at the last rebuild); datasets:
//   offsets           uint64   (n + 1)  row i is entries [offsets[i], offsets[i + 1])  "1"
//   j                 int32    (m)      partner grain                   "1"
//   shift_code        uint8    (m)      partner's image: (sx+1)*9 + (sy+1)*3 + (sz+1)  "1"
//   touching          uint8    (m)      "1"
//   sliding           uint8    (m)      "1"
//   spring_force      float64  (m, 3)   Mindlin spring (tangential history)  "N"
//   contact_force     float64  (m, 3)   on grain i at the last evaluation    "N"
//   pair_image        int16    (m, 3)   shift + image_i - image_j            "1"
//   reference_position float64 (n, 3)   grain positions at the last rebuild  "m"
#include "dem_scene/dem_state_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "dem_scene/dem_run_file.hpp"
#include "record/file_layout.hpp"
#include "record/h5_attributes.hpp"
#include "record/h5_read.hpp"
#include "record/run_recorder.hpp"
#include "record/writer_lock.hpp"

namespace pressrig::dem_scene {

namespace h5 = record::h5;
using dem::Vec3;

namespace {

// What one dataset holds: its type in the file and in memory, and its width (1, or 3 for a vector).
struct Column {
  const char* name;
  hid_t file_type;
  hid_t memory_type;
  hsize_t width;
  const char* units;
};

Column doubles(const char* name, const char* units) {
  return {name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, units};
}
Column vectors(const char* name, const char* units) {
  return {name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 3, units};
}
Column flags(const char* name) {
  return {name, H5T_STD_U8LE, H5T_NATIVE_UINT8, 1, "1"};
}

// Arrays go to and from the file as they lie in memory, without a copy: an element must be exactly its
// row's values (checked for every column at run time, where the HDF5 types are known).
void check_element_size(std::size_t element_bytes, const Column& column) {
  if (element_bytes != column.width * H5Tget_size(column.memory_type))
    throw std::logic_error(std::string("DEM state file: elements of ") + column.name + " are " +
                           std::to_string(element_bytes) + " bytes, not a row of the dataset");
}

// The datasets of each group with the arrays they hold, for the writer (a const state) and the reader alike,
// so that the two cannot drift apart. `visit(column, array)`.
template <class Particles, class Visit>
void for_each_grain_column(Particles& p, Visit&& visit) {
  visit(Column{"id", H5T_STD_I64LE, H5T_NATIVE_INT64, 1, "1"}, p.id);
  visit(vectors("position", "m"), p.position);
  visit(vectors("velocity", "m/s"), p.velocity);
  visit(vectors("angular_velocity", "rad/s"), p.angular_velocity);
  visit(vectors("force", "N"), p.force);
  visit(vectors("torque", "N m"), p.torque);
  visit(doubles("radius", "m"), p.radius);
  visit(doubles("mass", "kg"), p.mass);
  visit(doubles("inv_mass", "1/kg"), p.inv_mass);
  visit(doubles("inv_inertia", "1/(kg m^2)"), p.inv_inertia);
  visit(Column{"image", H5T_STD_I32LE, H5T_NATIVE_INT32, 3, "1"}, p.image);
}

template <class Contacts, class Visit>
void for_each_wall_column(Contacts& c, Visit&& visit) {
  visit(flags("touching"), c.touching);
  visit(flags("sliding"), c.sliding);
  visit(vectors("spring_force", "N"), c.history);  // TangentialHistory is its elastic force alone
  visit(vectors("force", "N"), c.force);
  visit(doubles("work", "J"), c.work);
}

// The list's entries are 32-byte records in memory and one dataset per field in the file.
struct EntryFields {
  std::vector<std::int32_t> j;
  std::vector<std::uint8_t> shift_code, touching, sliding;
  std::vector<dem::TangentialHistory> history;
};

EntryFields unpack(const std::vector<dem::NeighbourEntry>& entries) {
  EntryFields f;
  for (const dem::NeighbourEntry& e : entries) {
    f.j.push_back(e.j);
    f.shift_code.push_back(e.shift_code);
    f.touching.push_back(e.touching);
    f.sliding.push_back(e.sliding);
    f.history.push_back(e.history);
  }
  return f;
}

std::vector<dem::NeighbourEntry> pack(const EntryFields& f) {
  std::vector<dem::NeighbourEntry> entries(f.j.size());
  for (std::size_t k = 0; k < entries.size(); ++k)
    entries[k] = {f.history[k], f.j[k], f.shift_code[k], f.touching[k], f.sliding[k]};
  return entries;
}

// The datasets with one row per entry (offsets and reference_position have others).
template <class List, class Fields, class Visit>
void for_each_entry_column(List& list, Fields& fields, Visit&& visit) {
  visit(Column{"j", H5T_STD_I32LE, H5T_NATIVE_INT32, 1, "1"}, fields.j);
  visit(flags("shift_code"), fields.shift_code);
  visit(flags("touching"), fields.touching);
  visit(flags("sliding"), fields.sliding);
  visit(vectors("spring_force", "N"), fields.history);
  visit(vectors("contact_force", "N"), list.contact_force);
  visit(Column{"pair_image", H5T_STD_I16LE, H5T_NATIVE_INT16, 3, "1"}, list.pair_images);
}

Column offsets_column() {
  return {"offsets", H5T_STD_U64LE, H5T_NATIVE_UINT64, 1, "1"};
}
Column reference_position_column() {
  return vectors("reference_position", "m");
}

std::string wall_name(std::uint64_t k) {
  return std::to_string(k);
}

// ---- writing

template <typename T>
void write_column(hid_t group, const Column& column, const std::vector<T>& values, const std::string& where) {
  check_element_size(sizeof(T), column);
  const std::string dataset_where = where + "/" + column.name;
  const hsize_t dims[2] = {values.size(), column.width};
  h5::Handle space = h5::checked_dataspace(H5Screate_simple(column.width == 1 ? 1 : 2, dims, nullptr),
                                           dataset_where, "H5Screate_simple");
  h5::Handle dataset = h5::checked_dataset(
      H5Dcreate2(group, column.name, column.file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      dataset_where, "H5Dcreate2");
  if (!values.empty())
    h5::check_status(
        H5Dwrite(dataset.get(), column.memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
        dataset_where, "H5Dwrite");
  h5::write_string_attribute(dataset.get(), "units", column.units, dataset_where);
}

h5::Handle create_group(hid_t parent, const std::string& name, const std::string& where) {
  return h5::checked_group(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), where,
                           "H5Gcreate2");
}

void write_vector_attribute(hid_t object, const char* name, const Vec3& value, const std::string& where) {
  h5::write_array_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, value.data(), 3, where);
}

const char* shape_name(dem::WallShape shape) {
  return shape == dem::WallShape::plane ? "plane" : "cylinder";
}

void write_walls(hid_t file, const dem::DemState& state, const std::string& context) {
  if (state.wall_contacts.size() != state.walls.size())
    throw record::RecorderError(context + ": the state has " + std::to_string(state.walls.size()) +
                                " walls but contact state for " + std::to_string(state.wall_contacts.size()));
  const h5::Handle walls = create_group(file, "walls", context + " /walls");
  for (std::size_t k = 0; k < state.walls.size(); ++k) {
    const dem::Wall& wall = state.walls[k];
    const std::string where = context + " /walls/" + wall_name(k);
    const h5::Handle group = create_group(walls.get(), wall_name(k), where);
    const hid_t g = group.get();
    h5::write_string_attribute(g, "name", wall.name, where);
    h5::write_string_attribute(g, "shape", shape_name(wall.shape), where);
    write_vector_attribute(g, "point", wall.point, where);
    write_vector_attribute(g, "normal", wall.normal, where);
    h5::write_double_attribute(g, "radius", wall.radius, where);
    write_vector_attribute(g, "velocity", wall.velocity, where);
    if (state.wall_tracks.size() == state.walls.size()) {  // none before the system's first run
      const dem::WallTrack& track = state.wall_tracks[k];
      write_vector_attribute(g, "reckoned_from", track.origin, where);
      write_vector_attribute(g, "reckoned_velocity", track.velocity, where);
      h5::write_double_attribute(g, "reckoned_time_step", track.time_step, where);
      h5::write_uint64_attribute(g, "reckoned_steps", track.steps, where);
    }
    for_each_wall_column(state.wall_contacts[k], [&](const Column& column, const auto& values) {
      write_column(g, column, values, where);
    });
  }
}

void write_contents(hid_t file, const dem::DemState& state, const DemStateInfo& info,
                    const std::string& context) {
  h5::write_string_attribute(file, "format", dem_state_format, context);
  h5::write_int64_attribute(file, "format_version", dem_state_format_version, context);
  h5::write_string_attribute(file, "scene_name", info.scene_name, context);
  h5::write_string_attribute(file, "scene_sha256", info.scene_sha256, context);
  h5::write_string_attribute(file, "software_version", info.software_version, context);
  h5::write_string_attribute(file, "written_time", info.written_time, context);
  h5::write_double_attribute(file, "time_step", info.time_step, context);
  h5::write_uint64_attribute(file, "steps_done", info.steps_done, context);
  h5::write_double_attribute(file, "time", state.time, context);
  h5::write_double_attribute(file, "time_reckoned_from", state.clock.origin, context);
  h5::write_double_attribute(file, "time_reckoned_time_step", state.clock.time_step, context);
  h5::write_uint64_attribute(file, "time_reckoned_steps", state.clock.steps, context);
  h5::write_uint64_attribute(file, "steps", state.steps, context);
  h5::write_uint64_attribute(file, "grains", state.particles.size(), context);
  {
    const std::string where = context + " /grains";
    const h5::Handle grains = create_group(file, "grains", where);
    for_each_grain_column(state.particles, [&](const Column& column, const auto& values) {
      write_column(grains.get(), column, values, where);
    });
  }
  {
    const std::string where = context + " /box";
    const h5::Handle box = create_group(file, "box", where);
    write_vector_attribute(box.get(), "lo", state.box.lo, where);
    write_vector_attribute(box.get(), "hi", state.box.hi, where);
    const std::uint8_t periodic[3] = {state.box.periodic[0], state.box.periodic[1], state.box.periodic[2]};
    h5::write_array_attribute(box.get(), "periodic", H5T_STD_U8LE, H5T_NATIVE_UINT8, periodic, 3, where);
  }
  write_walls(file, state, context);
  const dem::NeighbourList::State& list = state.neighbours;
  const std::string where = context + " /neighbours";
  const h5::Handle neighbours = create_group(file, "neighbours", where);
  const hid_t g = neighbours.get();
  h5::write_double_attribute(g, "skin", list.skin, where);
  write_vector_attribute(g, "reference_length", list.reference_length, where);
  write_column(g, offsets_column(), list.offsets, where);
  const EntryFields fields = unpack(list.entries);
  for_each_entry_column(list, fields, [&](const Column& column, const auto& values) {
    write_column(g, column, values, where);
  });
  write_column(g, reference_position_column(), list.reference_positions, where);
}

// HDF5 leaves the data in the page cache; the rename must not reach the disk before it, or a machine that
// goes down in between could show a state file of zeros under the real name.
void sync_to_disk(const std::string& path, const std::string& context) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  const bool synced = fd >= 0 && ::fsync(fd) == 0;
  const int reason = errno;
  if (fd >= 0) ::close(fd);
  if (!synced)
    throw record::RecorderError(context + ": cannot write " + path +
                                " to the disk: " + std::strerror(reason));
}

// ---- reading

std::string type_text(hid_t type) {
  const std::string bits = std::to_string(8 * H5Tget_size(type)) + "-bit ";
  switch (H5Tget_class(type)) {
    case H5T_FLOAT: return bits + "floats";
    case H5T_INTEGER: return bits + (H5Tget_sign(type) == H5T_SGN_NONE ? "unsigned" : "signed") + " integers";
    default: return "values that are not numbers";
  }
}

// HDF5 would convert another class, width or signedness on reading, and a state must come back to the bit.
void check_type(hid_t dataset, hid_t wanted, const std::string& where) {
  const h5::Handle type = h5::checked_type(H5Dget_type(dataset), where, "H5Dget_type");
  const bool same = H5Tget_class(type.get()) == H5Tget_class(wanted) &&
                    H5Tget_size(type.get()) == H5Tget_size(wanted) &&
                    (H5Tget_class(wanted) != H5T_INTEGER || H5Tget_sign(type.get()) == H5Tget_sign(wanted));
  if (!same)
    throw record::RecorderError(where + " holds " + type_text(type.get()) + ", not " + type_text(wanted));
}

std::string shape_text(const std::vector<hsize_t>& dims) {
  std::string text;
  for (const hsize_t d : dims) text += (text.empty() ? "" : " x ") + std::to_string(d);
  return text.empty() ? "a scalar" : text;
}

// How many rows a dataset must have, and what says so (for the message).
struct Rows {
  std::uint64_t count;
  std::string reason;
};

class StateReader {
 public:
  StateReader(hid_t file, std::string context) : file_(file), context_(std::move(context)) {}
  const std::string& context() const { return context_; }

  // Reads dataset `group`/column.name, which must have rows.count rows of column.width values, into `out`.
  template <typename T>
  void read(const std::string& group, const Column& column, const Rows& rows, std::vector<T>& out) const {
    check_element_size(sizeof(T), column);
    const std::string path = group + "/" + column.name;
    const std::string where = context_ + ": " + path;
    require_link(path, "dataset");
    const h5::Handle dataset =
        h5::checked_dataset(H5Dopen2(file_, path.c_str(), H5P_DEFAULT), where, "H5Dopen2");
    check_type(dataset.get(), column.file_type, where);
    const h5::Handle space = h5::checked_dataspace(H5Dget_space(dataset.get()), where, "H5Dget_space");
    const int rank = H5Sget_simple_extent_ndims(space.get());
    h5::check_status(rank, where, "H5Sget_simple_extent_ndims");
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
    h5::check_status(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), where,
                     "H5Sget_simple_extent_dims");
    if (column.width == 1 ? rank != 1 : rank != 2 || dims[1] != column.width)
      throw record::RecorderError(where + " has shape " + shape_text(dims) + ", not rows" +
                                  (column.width == 1 ? "" : " x " + std::to_string(column.width)));
    if (dims[0] != rows.count)
      throw record::RecorderError(where + " has " + std::to_string(dims[0]) + " rows, " + rows.reason);
    h5::check_rows_fit_the_file(dataset.get(), 0, dims[0], sizeof(T), where);
    out.resize(dims[0]);
    if (!out.empty())
      h5::check_status(H5Dread(dataset.get(), column.memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
                       where, "H5Dread");
  }

  h5::Handle open_group(const std::string& path) const {
    require_link(path, "group");
    return h5::checked_group(H5Gopen2(file_, path.c_str(), H5P_DEFAULT), context_ + ": " + path, "H5Gopen2");
  }

 private:
  // A missing object means a damaged file, which HDF5 would describe in a dozen lines of its internals.
  void require_link(const std::string& path, const char* what) const {
    const std::size_t slash = path.rfind('/');
    const bool parent_exists = slash == 0 || H5Lexists(file_, path.substr(0, slash).c_str(), H5P_DEFAULT) > 0;
    if (!parent_exists || H5Lexists(file_, path.c_str(), H5P_DEFAULT) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      throw record::RecorderError(context_ + ": damaged file: no " + what + " " + path);
    }
  }

  hid_t file_;
  std::string context_;
};

template <typename T>
T read_number(hid_t object, const char* name, hid_t memory_type, const std::string& where) {
  T value{};
  h5::read_array_attribute(object, name, memory_type, &value, 1, where);
  return value;
}

Vec3 read_vector(hid_t object, const char* name, const std::string& where) {
  Vec3 value;
  h5::read_array_attribute(object, name, H5T_NATIVE_DOUBLE, value.data(), 3, where);
  return value;
}

std::string read_string(const std::map<std::string, std::string>& attributes, const char* name,
                        const std::string& where) {
  const auto found = attributes.find(name);
  if (found == attributes.end())
    throw record::RecorderError(where + ": damaged file: no attribute '" + name + "'");
  return found->second;
}

// Opens the file and checks that it is a state file this pressrig reads; `attributes` gets its root's.
h5::Handle open_state_file(const std::string& path, const std::string& context,
                           std::map<std::string, std::string>& attributes) {
  h5::Handle file = h5::open_for_reading(path, context);
  attributes = h5::read_attributes(file.get(), context);
  const auto found = attributes.find("format");
  const std::string format = found == attributes.end() ? "" : found->second;
  if (format != dem_state_format) {
    const std::string quoted = "(format '" + format + "')";
    const std::string what = format == dem_run_format                ? "a DEM run file " + quoted
                             : format == record::layout::format_name ? "a press run file " + quoted
                             : format.empty() ? "an HDF5 file without a pressrig format attribute"
                                              : "an HDF5 file of another kind " + quoted;
    throw record::RecorderError(context + ": this is " + what +
                                ", not a DEM state file; a state file is what `pressrig dem SCENE.json "
                                "--state-out STATE.h5` saves");
  }
  h5::check_format_version(attributes, dem_state_format_version, context);
  return file;
}

std::vector<dem::Wall> read_walls(const StateReader& reader) {
  const h5::Handle walls = reader.open_group("/walls");
  H5G_info_t members{};
  h5::check_status(H5Gget_info(walls.get(), &members), reader.context() + ": /walls", "H5Gget_info");
  std::vector<dem::Wall> out;
  for (std::uint64_t k = 0; k < members.nlinks; ++k) {  // a member not named 0 .. count-1 leaves one missing
    const std::string path = "/walls/" + wall_name(k);
    const std::string where = reader.context() + ": " + path;
    const h5::Handle group = reader.open_group(path);
    const hid_t g = group.get();
    const auto attributes = h5::read_attributes(g, where);
    dem::Wall& wall = out.emplace_back();
    wall.name = read_string(attributes, "name", where);
    const std::string shape = read_string(attributes, "shape", where);
    if (shape != shape_name(dem::WallShape::plane) && shape != shape_name(dem::WallShape::cylinder))
      throw record::RecorderError(where + ": shape '" + shape + "' is neither plane nor cylinder");
    wall.shape =
        shape == shape_name(dem::WallShape::plane) ? dem::WallShape::plane : dem::WallShape::cylinder;
    wall.point = read_vector(g, "point", where);
    wall.normal = read_vector(g, "normal", where);
    wall.radius = read_number<double>(g, "radius", H5T_NATIVE_DOUBLE, where);
    wall.velocity = read_vector(g, "velocity", where);
  }
  return out;
}

// How the walls' positions are reckoned: every wall's, or none (a state taken before its system's first run).
std::vector<dem::WallTrack> read_wall_tracks(const StateReader& reader, const std::vector<dem::Wall>& walls) {
  std::vector<dem::WallTrack> tracks;
  bool first_reckoned = false;
  for (std::size_t k = 0; k < walls.size(); ++k) {
    const std::string path = "/walls/" + wall_name(k);
    const std::string where = reader.context() + ": " + path;
    const h5::Handle group = reader.open_group(path);
    const hid_t g = group.get();
    const bool reckoned = H5Aexists(g, "reckoned_from") > 0;
    if (k == 0) first_reckoned = reckoned;
    if (reckoned != first_reckoned)
      throw record::RecorderError(where +
                                  ": damaged file: some walls say how their position is reckoned "
                                  "(reckoned_from) and some do not");
    if (!reckoned) continue;
    dem::WallTrack& track = tracks.emplace_back();
    track.origin = read_vector(g, "reckoned_from", where);
    track.velocity = read_vector(g, "reckoned_velocity", where);
    track.time_step = read_number<double>(g, "reckoned_time_step", H5T_NATIVE_DOUBLE, where);
    track.steps = read_number<std::uint64_t>(g, "reckoned_steps", H5T_NATIVE_UINT64, where);
  }
  return tracks;
}

void read_neighbours(const StateReader& reader, const Rows& grains, dem::NeighbourList::State& list) {
  const h5::Handle group = reader.open_group("/neighbours");
  const std::string where = reader.context() + ": /neighbours";
  list.skin = read_number<double>(group.get(), "skin", H5T_NATIVE_DOUBLE, where);
  list.reference_length = read_vector(group.get(), "reference_length", where);
  const Rows row_offsets{grains.count + 1,
                         "one more than the state's " + std::to_string(grains.count) + " grains"};
  reader.read("/neighbours", offsets_column(), row_offsets, list.offsets);
  const Rows entries{list.offsets.back(), "the list's offsets end at " + std::to_string(list.offsets.back())};
  EntryFields fields;
  for_each_entry_column(list, fields, [&](const Column& column, auto& values) {
    reader.read("/neighbours", column, entries, values);
  });
  list.entries = pack(fields);
  reader.read("/neighbours", reference_position_column(), grains, list.reference_positions);
}

std::string state_context(const std::string& path) {
  return "DEM state file " + path;
}

// The file a state at `path` goes to: a symbolic link there is followed, so that the rename replaces what it
// names, not the link (which had become a regular file holding the new state, its target the old one).
std::string followed(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::is_symlink(std::filesystem::symlink_status(path, error))) return path;
  const std::filesystem::path target = std::filesystem::weakly_canonical(path, error);
  return error ? path : target.string();
}

}  // namespace

void write_dem_state_file(const std::string& named, const dem::DemState& state, const DemStateInfo& info) {
  h5::silence_error_printing();
  const std::string context = state_context(named);
  const std::string path = followed(named);
  const std::string partial = path + ".partial";
  bool created = false;
  try {
    record::WriterLock lock;  // before the file: released after it is closed
    h5::Handle file = h5::create_file(partial, context, lock);
    created = true;
    write_contents(file.get(), state, info, context);
    h5::check_status(file.close(), context, "H5Fclose");
    sync_to_disk(partial, context);
    // The probe before the run found no writer, but another run may have started onto this path since: a
    // rename would unlink its file under it (its rows gone, its run told only at its end)
    if (record::WriterLock::held_on(path))
      throw record::RecorderError(context + ": " + record::WriterLock::another_writer_text);
    if (std::rename(partial.c_str(), path.c_str()) != 0)
      throw record::RecorderError(context + ": cannot rename " + partial +
                                  " onto it: " + std::strerror(errno));
  } catch (...) {
    // create_file removes what it made when it fails itself; past it, the partial file is this writer's
    if (created) std::remove(partial.c_str());
    throw;
  }
}

std::string dem_state_file_problem(const std::string& named) {
  const std::string path = followed(named);
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) return "it is a directory";
  if (record::WriterLock::held_on(path)) return record::WriterLock::another_writer_text;
  const std::string partial = path + ".partial";
  // O_EXCL: never truncate or remove a file this probe did not create (another writer's partial file)
  const int fd = ::open(partial.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) {
    if (errno == EEXIST) return "";  // the writer replaces it
    return std::string("cannot create ") + partial + ": " + std::strerror(errno);
  }
  ::close(fd);
  std::remove(partial.c_str());
  return "";
}

LoadedDemState read_dem_state_file(const std::string& path) {
  h5::silence_error_printing();
  const std::string context = state_context(path);
  std::map<std::string, std::string> attributes;
  const h5::Handle file = open_state_file(path, context, attributes);
  const hid_t root = file.get();
  LoadedDemState loaded;
  DemStateInfo& info = loaded.info;
  info.scene_name = read_string(attributes, "scene_name", context);
  info.scene_sha256 = read_string(attributes, "scene_sha256", context);
  info.software_version = read_string(attributes, "software_version", context);
  info.written_time = read_string(attributes, "written_time", context);
  info.time_step = read_number<double>(root, "time_step", H5T_NATIVE_DOUBLE, context);
  if (!(info.time_step >= 0.0) || !std::isfinite(info.time_step))  // (0: a state no run saved)
    throw record::RecorderError(context + ": its time_step, " + std::to_string(info.time_step) +
                                " s, is not a time step");
  info.steps_done = read_number<std::uint64_t>(root, "steps_done", H5T_NATIVE_UINT64, context);
  dem::DemState& state = loaded.state;
  state.time = read_number<double>(root, "time", H5T_NATIVE_DOUBLE, context);
  state.clock.origin = read_number<double>(root, "time_reckoned_from", H5T_NATIVE_DOUBLE, context);
  state.clock.time_step = read_number<double>(root, "time_reckoned_time_step", H5T_NATIVE_DOUBLE, context);
  state.clock.steps = read_number<std::uint64_t>(root, "time_reckoned_steps", H5T_NATIVE_UINT64, context);
  state.steps = read_number<std::uint64_t>(root, "steps", H5T_NATIVE_UINT64, context);
  const std::uint64_t n = read_number<std::uint64_t>(root, "grains", H5T_NATIVE_UINT64, context);
  const Rows grains{n, "the state has " + std::to_string(n) + " grains"};

  const StateReader reader(root, context);
  for_each_grain_column(state.particles, [&](const Column& column, auto& values) {
    reader.read("/grains", column, grains, values);
  });
  {
    const h5::Handle box = reader.open_group("/box");
    const std::string where = context + ": /box";
    state.box.lo = read_vector(box.get(), "lo", where);
    state.box.hi = read_vector(box.get(), "hi", where);
    std::uint8_t periodic[3];
    h5::read_array_attribute(box.get(), "periodic", H5T_NATIVE_UINT8, periodic, 3, where);
    for (std::size_t k = 0; k < 3; ++k) {
      if (periodic[k] > 1)
        throw record::RecorderError(where + ": periodic holds " + std::to_string(periodic[k]) + " for axis " +
                                    std::to_string(k) + " (1 periodic, 0 bounded)");
      state.box.periodic[k] = periodic[k] != 0;
    }
  }
  state.walls = read_walls(reader);
  state.wall_tracks = read_wall_tracks(reader, state.walls);
  state.wall_contacts.resize(state.walls.size());
  for (std::size_t k = 0; k < state.walls.size(); ++k)
    for_each_wall_column(state.wall_contacts[k], [&](const Column& column, auto& values) {
      reader.read("/walls/" + wall_name(k), column, grains, values);
    });
  read_neighbours(reader, grains, state.neighbours);
  return loaded;
}

std::vector<dem::Wall> read_dem_state_walls(const std::string& path) {
  h5::silence_error_printing();
  const std::string context = state_context(path);
  std::map<std::string, std::string> attributes;
  const h5::Handle file = open_state_file(path, context, attributes);
  return read_walls(StateReader(file.get(), context));
}

}  // namespace pressrig::dem_scene
