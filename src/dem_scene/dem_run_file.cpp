#include "dem_scene/dem_run_file.hpp"

#include <chrono>
#include <ctime>
#include <functional>

#include "record/h5_attributes.hpp"
#include "record/run_recorder.hpp"

namespace pressrig::dem_scene {

namespace h5 = record::h5;

namespace {

void write_double_attribute(hid_t object, const std::string& name, double value, const std::string& context) {
  const std::string where = context + " attribute '" + name + "'";
  h5::Handle space = h5::checked_dataspace(H5Screate(H5S_SCALAR), where, "H5Screate");
  h5::Handle attribute = h5::checked_attribute(
      H5Acreate2(object, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), where,
      "H5Acreate2");
  h5::check_status(H5Awrite(attribute.get(), H5T_NATIVE_DOUBLE, &value), where, "H5Awrite");
}

// A dataset of `rows` x `columns` (columns 1: one-dimensional) with its `units` attribute.
void write_table(hid_t group, const std::string& name, hid_t file_type, hid_t memory_type, const void* data,
                 std::size_t rows, std::size_t columns, const std::string& units,
                 const std::string& context) {
  const std::string where = context + " dataset '" + name + "'";
  const hsize_t dims[2] = {static_cast<hsize_t>(rows), static_cast<hsize_t>(columns)};
  h5::Handle space =
      h5::checked_dataspace(H5Screate_simple(columns == 1 ? 1 : 2, dims, nullptr), where, "H5Screate_simple");
  h5::Handle dataset = h5::checked_dataset(
      H5Dcreate2(group, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), where,
      "H5Dcreate2");
  if (rows > 0)
    h5::check_status(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), where,
                     "H5Dwrite");
  h5::write_string_attribute(dataset.get(), "units", units, where);
}

void write_doubles(hid_t group, const std::string& name, const std::vector<double>& values,
                   std::size_t columns, const std::string& units, const std::string& context) {
  write_table(group, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(), values.size() / columns, columns,
              units, context);
}

void write_uint64s(hid_t group, const std::string& name, const std::vector<std::uint64_t>& values,
                   const std::string& context) {
  write_table(group, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, values.data(), values.size(), 1, "1", context);
}

void write_int64s(hid_t group, const std::string& name, const std::vector<std::int64_t>& values,
                  const std::string& context) {
  write_table(group, name, H5T_STD_I64LE, H5T_NATIVE_INT64, values.data(), values.size(), 1, "1", context);
}

template <class Row>
std::vector<double> column(const std::vector<Row>& rows, const std::function<double(const Row&)>& get) {
  std::vector<double> out;
  out.reserve(rows.size());
  for (const Row& row : rows) out.push_back(get(row));
  return out;
}

template <class Row>
std::vector<double> vector_column(const std::vector<Row>& rows,
                                  const std::function<dem::Vec3(const Row&)>& get) {
  std::vector<double> out;
  out.reserve(3 * rows.size());
  for (const Row& row : rows) {
    const dem::Vec3 v = get(row);
    out.insert(out.end(), {v.x(), v.y(), v.z()});
  }
  return out;
}

h5::Handle make_group(hid_t parent, const std::string& name, const std::string& context) {
  return h5::checked_group(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                           context + " group '" + name + "'", "H5Gcreate2");
}

}  // namespace

std::string utc_now_iso8601() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buffer;
}

DemRunFile::DemRunFile(std::string path, const DemRunInfo& info) : path_(std::move(path)) {
  h5::silence_error_printing();
  const std::string context = "DEM run file " + path_;
  file_ = h5::checked_file(H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), context,
                           "H5Fcreate");
  const hid_t root = file_.get();
  h5::write_string_attribute(root, "format", dem_run_format, context);
  h5::write_int64_attribute(root, "format_version", dem_run_format_version, context);
  h5::write_string_attribute(root, "scene_name", info.scene_name, context);
  h5::write_string_attribute(root, "scene_file", info.scene_file, context);
  h5::write_string_attribute(root, "scene_text", info.scene_text, context);
  h5::write_string_attribute(root, "scene_sha256", info.scene_sha256, context);
  h5::write_string_attribute(root, "software_version", info.software_version, context);
  h5::write_string_attribute(root, "start_time", info.start_time, context);
  h5::write_uint64_attribute(root, "grains", info.grains, context);
  write_double_attribute(root, "time_step", info.time_step, context);
  write_double_attribute(root, "rayleigh_time", info.rayleigh_time, context);
  h5::write_uint64_attribute(root, "steps_requested", info.steps_requested, context);
  h5::write_int64_attribute(root, "threads", info.threads, context);
  // Rewritten by finish(); a file that still says "running" comes from a run that never finished.
  h5::write_fixed_string_attribute(root, "end_status", "running", 16, context);
  h5::check_status(H5Fflush(root, H5F_SCOPE_GLOBAL), context, "H5Fflush");
}

dem::SceneCallbacks DemRunFile::callbacks() {
  dem::SceneCallbacks cb;
  cb.thermo = [this](const dem::ThermoRow& row) { thermo_.push_back(row); };
  cb.trajectory = [this](const std::vector<dem::TrajectoryRow>& rows) {
    trajectories_.insert(trajectories_.end(), rows.begin(), rows.end());
  };
  cb.contacts = [this](std::uint64_t step, double time, const std::vector<dem::ContactRow>& rows) {
    for (const dem::ContactRow& row : rows) {
      contacts_.step.push_back(step);
      contacts_.time.push_back(time);
      contacts_.i.push_back(row.id_i);
      contacts_.j.push_back(row.id_j);
      contacts_.force.insert(contacts_.force.end(),
                             {row.force_on_i.x(), row.force_on_i.y(), row.force_on_i.z()});
      contacts_.normal.insert(contacts_.normal.end(), {row.normal.x(), row.normal.y(), row.normal.z()});
      contacts_.normal_force.push_back(row.force_on_i.dot(row.normal));
      contacts_.overlap.push_back(row.overlap);
      contacts_.sliding.push_back(row.sliding ? 1 : 0);
    }
  };
  return cb;
}

void DemRunFile::finish(const dem::SceneResult& result, const std::string& end_status,
                        const std::string& end_time) {
  const std::string context = "DEM run file " + path_;
  const hid_t root = file_.get();
  using T = dem::ThermoRow;
  {
    h5::Handle g = make_group(root, "thermo", context);
    const std::string where = context + " /thermo";
    std::vector<std::uint64_t> steps;
    for (const T& row : thermo_) steps.push_back(row.step);
    write_uint64s(g.get(), "step", steps, where);
    write_doubles(g.get(), "time", column<T>(thermo_, [](const T& r) { return r.time; }), 1, "s", where);
    write_doubles(g.get(), "kinetic_energy", column<T>(thermo_, [](const T& r) { return r.kinetic_energy; }),
                  1, "J", where);
    write_doubles(g.get(), "elastic_energy", column<T>(thermo_, [](const T& r) { return r.elastic_energy; }),
                  1, "J", where);
    write_doubles(g.get(), "pressure", column<T>(thermo_, [](const T& r) { return r.pressure; }), 1, "Pa",
                  where);
    write_doubles(g.get(), "contact_pressure",
                  column<T>(thermo_, [](const T& r) { return r.contact_pressure; }), 1, "Pa", where);
    const char* stress_names[3] = {"sigma_xx", "sigma_yy", "sigma_zz"};
    const char* box_names[3] = {"box_length_x", "box_length_y", "box_length_z"};
    for (int k = 0; k < 3; ++k) {
      write_doubles(g.get(), stress_names[k],
                    column<T>(thermo_, [k](const T& r) { return r.normal_stress[k]; }), 1, "Pa", where);
      write_doubles(g.get(), box_names[k], column<T>(thermo_, [k](const T& r) { return r.box_length[k]; }), 1,
                    "m", where);
    }
    write_doubles(g.get(), "coordination", column<T>(thermo_, [](const T& r) { return r.coordination; }), 1,
                  "1", where);
    write_doubles(g.get(), "coordination_without_rattlers",
                  column<T>(thermo_, [](const T& r) { return r.coordination_without_rattlers; }), 1, "1",
                  where);
    write_doubles(g.get(), "sliding_fraction",
                  column<T>(thermo_, [](const T& r) { return r.sliding_fraction; }), 1, "1", where);
  }
  using R = dem::TrajectoryRow;
  {
    h5::Handle g = make_group(root, "trajectories", context);
    const std::string where = context + " /trajectories";
    std::vector<std::uint64_t> steps;
    std::vector<std::int64_t> ids;
    for (const R& row : trajectories_) {
      steps.push_back(row.step);
      ids.push_back(row.id);
    }
    write_uint64s(g.get(), "step", steps, where);
    write_doubles(g.get(), "time", column<R>(trajectories_, [](const R& r) { return r.time; }), 1, "s",
                  where);
    write_int64s(g.get(), "id", ids, where);
    write_doubles(g.get(), "position", vector_column<R>(trajectories_, [](const R& r) { return r.position; }),
                  3, "m", where);
    write_doubles(g.get(), "velocity", vector_column<R>(trajectories_, [](const R& r) { return r.velocity; }),
                  3, "m/s", where);
    write_doubles(g.get(), "angular_velocity",
                  vector_column<R>(trajectories_, [](const R& r) { return r.angular_velocity; }), 3, "rad/s",
                  where);
  }
  {
    h5::Handle g = make_group(root, "contacts", context);
    const std::string where = context + " /contacts";
    write_uint64s(g.get(), "step", contacts_.step, where);
    write_doubles(g.get(), "time", contacts_.time, 1, "s", where);
    write_int64s(g.get(), "i", contacts_.i, where);
    write_int64s(g.get(), "j", contacts_.j, where);
    write_doubles(g.get(), "force_on_i", contacts_.force, 3, "N", where);
    write_doubles(g.get(), "normal", contacts_.normal, 3, "1", where);
    write_doubles(g.get(), "normal_force", contacts_.normal_force, 1, "N", where);
    write_doubles(g.get(), "overlap", contacts_.overlap, 1, "m", where);
    write_table(g.get(), "sliding", H5T_STD_U8LE, H5T_NATIVE_UINT8, contacts_.sliding.data(),
                contacts_.sliding.size(), 1, "1", where);
  }
  h5::rewrite_fixed_string_attribute(root, "end_status", end_status, context);
  h5::write_string_attribute(root, "end_time", end_time, context);
  h5::write_string_attribute(root, "blowup_message", result.stability.message, context);
  h5::write_uint64_attribute(root, "blowup_step", result.stability.ok() ? 0 : result.stability.step, context);
  h5::write_uint64_attribute(root, "steps_done", result.steps_done, context);
  h5::check_status(file_.close(), context, "H5Fclose");
}

}  // namespace pressrig::dem_scene
