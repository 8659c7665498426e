#include "dem_scene/dem_run_file.hpp"

#include <cstdio>
#include <ctime>

#include "record/h5_attributes.hpp"
#include "record/h5_extendible.hpp"
#include "record/run_recorder.hpp"

namespace pressrig::dem_scene {

namespace h5 = record::h5;

namespace {

constexpr std::size_t end_status_bytes = 16;
constexpr std::size_t end_time_bytes = 40;
constexpr std::size_t message_bytes = 1024;
// A thermo row is written every thermo_every steps, trajectories a few rows at a time, a contact snapshot
// thousands to millions of rows at once.
constexpr hsize_t thermo_chunk_rows = 256;
constexpr hsize_t trajectory_chunk_rows = 1024;
constexpr hsize_t contact_chunk_rows = 16384;
// Rows are flushed (and reach SWMR readers) after a step's records once this long has passed since the last
// flush; a table with this many bytes waiting (a large contact snapshot) is written at once. Writing each row
// as it comes cost 25 us a row (15 datasets extended and written), four times the steps of a 60-grain gas
// recorded every step.
constexpr auto flush_interval = std::chrono::seconds(1);
constexpr std::size_t write_block_bytes = std::size_t{4} << 20;

struct ColumnSpec {
  const char* name;
  hid_t file_type;
  hid_t memory_type;
  hsize_t width;  // values per row: 1, or 3 for a vector
  const char* units;
  const char* long_name;  // for HDFView and NeXus readers, as the press run file's columns have
};

std::vector<ColumnSpec> thermo_columns() {
  std::vector<ColumnSpec> columns{{"step", H5T_STD_U64LE, H5T_NATIVE_UINT64, 1, "1", "integration step"}};
  struct Quantity {
    const char *name, *units, *long_name;
  };
  for (const Quantity& q : std::initializer_list<Quantity>{
           {"time", "s", "simulated time"},
           {"kinetic_energy", "J", "kinetic energy, translational plus rotational"},
           {"elastic_energy", "J", "elastic energy stored in the contacts"},
           {"pressure", "Pa", "pressure, contact and kinetic, compression positive"},
           {"contact_pressure", "Pa", "contact part of the pressure"},
           {"sigma_xx", "Pa", "stress xx, compression positive"},
           {"sigma_yy", "Pa", "stress yy, compression positive"},
           {"sigma_zz", "Pa", "stress zz, compression positive"},
           {"box_length_x", "m", "box length along x"},
           {"box_length_y", "m", "box length along y"},
           {"box_length_z", "m", "box length along z"},
           {"coordination", "1", "mean contacts per grain"},
           {"coordination_without_rattlers", "1", "mean contacts per grain, rattlers removed"},
           {"sliding_fraction", "1", "fraction of the contacts at their Coulomb cap"}})
    columns.push_back({q.name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, q.units, q.long_name});
  return columns;
}

std::vector<ColumnSpec> trajectory_columns() {
  return {{"step", H5T_STD_U64LE, H5T_NATIVE_UINT64, 1, "1", "integration step"},
          {"time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, "s", "simulated time"},
          {"id", H5T_STD_I64LE, H5T_NATIVE_INT64, 1, "1", "grain id"},
          {"position", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 3, "m", "grain centre, unwrapped"},
          {"velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 3, "m/s", "grain velocity"},
          {"angular_velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 3, "rad/s", "grain angular velocity"}};
}

std::vector<ColumnSpec> contact_columns() {
  return {{"step", H5T_STD_U64LE, H5T_NATIVE_UINT64, 1, "1", "integration step of the snapshot"},
          {"time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, "s", "simulated time of the snapshot"},
          {"i", H5T_STD_I64LE, H5T_NATIVE_INT64, 1, "1", "grain id"},
          {"j", H5T_STD_I64LE, H5T_NATIVE_INT64, 1, "1", "partner grain id, or -(wall index + 1)"},
          {"force_on_i", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 3, "N", "contact force on grain i"},
          {"normal", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 3, "1", "unit normal from j to i"},
          {"normal_force", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, "N", "normal force, compression positive"},
          {"overlap", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, "m", "overlap of the two surfaces"},
          {"sliding", H5T_STD_U8LE, H5T_NATIVE_UINT8, 1, "1", "1 at the Coulomb cap, 0 sticking"}};
}

void push_vector(std::vector<double>& out, const dem::Vec3& v) {
  out.insert(out.end(), {v.x(), v.y(), v.z()});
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

DemRunFile::DemRunFile(std::string path, const DemRunInfo& info, record::ExistingFile existing)
    : path_(std::move(path)) {
  h5::silence_error_printing();
  const std::string context = "DEM run file " + path_;
  file_ = h5::create_file(path_, context, lock_, existing);
  // A half-written layout (a full disk shows first in H5Fstart_swmr_write) is no file a reader opens.
  try {
    write_layout(info, context);
  } catch (...) {
    for (Table* table : {&thermo_, &trajectories_, &contacts_}) table->columns.clear();
    file_.close();
    if (lock_.names_the_file_at(path_)) std::remove(path_.c_str());  // under the lock, released after
    throw;
  }
  last_flush_ = std::chrono::steady_clock::now();
}

void DemRunFile::write_layout(const DemRunInfo& info, const std::string& context) {
  const hid_t root = file_.get();
  h5::write_string_attribute(root, "format", dem_run_format, context);
  h5::write_int64_attribute(root, "format_version", dem_run_format_version, context);
  h5::write_string_attribute(root, "scene_name", info.scene_name, context);
  h5::write_string_attribute(root, "scene_file", info.scene_file, context);
  h5::write_string_attribute(root, "scene_text", info.scene_text, context);
  h5::write_string_attribute(root, "scene_sha256", info.scene_sha256, context);
  h5::write_string_attribute(root, "software_version", info.software_version, context);
  h5::write_string_attribute(root, "continued_from", info.continued_from, context);
  if (!info.continued_from.empty()) {
    h5::write_string_attribute(root, "continued_from_scene_sha256", info.continued_from_scene_sha256,
                               context);
    h5::write_string_attribute(root, "continued_from_written_time", info.continued_from_written_time,
                               context);
    h5::write_uint64_attribute(root, "continued_from_step", info.continued_from_step, context);
  }
  h5::write_string_attribute(root, "start_time", info.start_time, context);
  h5::write_uint64_attribute(root, "grains", info.grains, context);
  h5::write_double_attribute(root, "time_step", info.time_step, context);
  h5::write_double_attribute(root, "rayleigh_time", info.rayleigh_time, context);
  h5::write_uint64_attribute(root, "steps_requested", info.steps_requested, context);
  h5::write_int64_attribute(root, "threads", info.threads, context);
  // Created now with room for their final values (SWMR write mode forbids creating attributes) and rewritten
  // by finish(): a file that still says "running" comes from a run that never finished.
  h5::write_fixed_string_attribute(root, "end_status", "running", end_status_bytes, context);
  h5::write_fixed_string_attribute(root, "end_time", "", end_time_bytes, context);
  h5::write_fixed_string_attribute(root, "blowup_message", "", message_bytes, context);
  h5::write_uint64_attribute(root, "blowup_step", 0, context);
  h5::write_uint64_attribute(root, "steps_done", 0, context);

  const auto create = [&](Table& table, const char* group_name, const std::vector<ColumnSpec>& columns,
                          hsize_t chunk_rows) {
    const std::string where = context + " /" + group_name;
    h5::Handle group = h5::checked_group(H5Gcreate2(root, group_name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                                         where, "H5Gcreate2");
    for (const ColumnSpec& spec : columns) {
      const std::string dataset_where = where + "/" + spec.name;
      h5::Handle dataset = h5::create_extendible(group.get(), spec.name, spec.file_type, chunk_rows, nullptr,
                                                 dataset_where, spec.width);
      h5::write_string_attribute(dataset.get(), "units", spec.units, dataset_where);
      h5::write_string_attribute(dataset.get(), "long_name", spec.long_name, dataset_where);
      table.columns.push_back(
          {std::move(dataset), spec.memory_type, spec.width, H5Tget_size(spec.memory_type), {}});
    }
  };
  create(thermo_, "thermo", thermo_columns(), thermo_chunk_rows);
  create(trajectories_, "trajectories", trajectory_columns(), trajectory_chunk_rows);
  create(contacts_, "contacts", contact_columns(), contact_chunk_rows);
  h5::check_status(H5Fstart_swmr_write(root), context, "H5Fstart_swmr_write");
}

void DemRunFile::append(Table& table, std::size_t rows, const std::vector<const void*>& column_data) {
  if (rows == 0) return;
  unflushed_ = true;
  std::size_t block_bytes = 0;
  for (const Column& column : table.columns) block_bytes += rows * column.width * column.value_bytes;
  if (table.pending_rows == 0 && block_bytes >= write_block_bytes) {
    // a large block (a million-grain contact snapshot is 200 MB) goes to the file without a copy
    write_rows(table, rows, column_data);
    return;
  }
  std::size_t pending_bytes = 0;
  for (std::size_t k = 0; k < table.columns.size(); ++k) {
    Column& column = table.columns[k];
    const auto* bytes = static_cast<const unsigned char*>(column_data[k]);
    column.pending.insert(column.pending.end(), bytes, bytes + rows * column.width * column.value_bytes);
    pending_bytes += column.pending.size();
  }
  table.pending_rows += rows;
  if (pending_bytes >= write_block_bytes) write_pending(table);
}

void DemRunFile::write_rows(Table& table, std::size_t rows, const std::vector<const void*>& column_data) {
  for (std::size_t k = 0; k < table.columns.size(); ++k)
    h5::extend_and_write(table.columns[k].dataset.get(), table.columns[k].memory_type, table.rows, rows,
                         column_data[k], "DEM run file " + path_, table.columns[k].width);
  table.rows += rows;
}

void DemRunFile::write_pending(Table& table) {
  if (table.pending_rows == 0) return;
  std::vector<const void*> column_data;
  for (const Column& column : table.columns) column_data.push_back(column.pending.data());
  write_rows(table, table.pending_rows, column_data);
  for (Column& column : table.columns) column.pending.clear();
  table.pending_rows = 0;
}

void DemRunFile::flush() {
  for (Table* table : {&thermo_, &trajectories_, &contacts_}) write_pending(*table);
  h5::check_status(H5Fflush(file_.get(), H5F_SCOPE_GLOBAL), "DEM run file " + path_, "H5Fflush");
  for (Table* table : {&thermo_, &trajectories_, &contacts_}) table->durable_rows = table->rows;
  last_flush_ = std::chrono::steady_clock::now();
  unflushed_ = false;
}

void DemRunFile::flush_if_due() {
  if (unflushed_ && std::chrono::steady_clock::now() - last_flush_ >= flush_interval) flush();
}

template <class Write>
void DemRunFile::record(Write&& write) {
  if (failed()) return;
  try {
    write();
  } catch (const record::RecorderError& failure) {
    failure_ = failure.what();
  }
}

dem::SceneCallbacks DemRunFile::callbacks() {
  dem::SceneCallbacks cb;
  cb.thermo = [this](const dem::ThermoRow& row) {
    record([&] {
      const double values[] = {row.time,
                               row.kinetic_energy,
                               row.elastic_energy,
                               row.pressure,
                               row.contact_pressure,
                               row.normal_stress.x(),
                               row.normal_stress.y(),
                               row.normal_stress.z(),
                               row.box_length.x(),
                               row.box_length.y(),
                               row.box_length.z(),
                               row.coordination,
                               row.coordination_without_rattlers,
                               row.sliding_fraction};
      std::vector<const void*> columns{&row.step};
      for (const double& value : values) columns.push_back(&value);
      append(thermo_, 1, columns);
    });
  };
  cb.trajectory = [this](const std::vector<dem::TrajectoryRow>& rows) {
    record([&] {
      std::vector<std::uint64_t> steps;
      std::vector<std::int64_t> ids;
      std::vector<double> times, positions, velocities, spins;
      for (const dem::TrajectoryRow& row : rows) {
        steps.push_back(row.step);
        times.push_back(row.time);
        ids.push_back(row.id);
        push_vector(positions, row.position);
        push_vector(velocities, row.velocity);
        push_vector(spins, row.angular_velocity);
      }
      append(trajectories_, rows.size(),
             {steps.data(), times.data(), ids.data(), positions.data(), velocities.data(), spins.data()});
    });
  };
  cb.contacts = [this](std::uint64_t step, double time, const std::vector<dem::ContactRow>& rows) {
    record([&] {
      const std::vector<std::uint64_t> steps(rows.size(), step);
      const std::vector<double> times(rows.size(), time);
      std::vector<std::int64_t> i, j;
      std::vector<double> forces, normals, normal_forces, overlaps;
      std::vector<std::uint8_t> sliding;
      for (auto* ids : {&i, &j}) ids->reserve(rows.size());
      for (auto* vectors : {&forces, &normals}) vectors->reserve(3 * rows.size());
      for (auto* scalars : {&normal_forces, &overlaps}) scalars->reserve(rows.size());
      sliding.reserve(rows.size());
      for (const dem::ContactRow& row : rows) {
        i.push_back(row.id_i);
        j.push_back(row.id_j);
        push_vector(forces, row.force_on_i);
        push_vector(normals, row.normal);
        normal_forces.push_back(row.force_on_i.dot(row.normal));
        overlaps.push_back(row.overlap);
        sliding.push_back(row.sliding ? 1 : 0);
      }
      append(contacts_, rows.size(),
             {steps.data(), times.data(), i.data(), j.data(), forces.data(), normals.data(),
              normal_forces.data(), overlaps.data(), sliding.data()});
    });
  };
  // A step's records are complete here, so every table is durable up to the same step. Records more than a
  // second apart are each flushed as they come; closer ones, about once a second.
  cb.records_done = [this](std::uint64_t) { record([&] { flush_if_due(); }); };
  return cb;
}

void DemRunFile::finish(const dem::SceneResult& result, const std::string& end_status,
                        const std::string& end_time) {
  h5::silence_error_printing();
  const std::string context = "DEM run file " + path_;
  if (!file_.valid()) throw record::RecorderError(context + ": already closed");
  if (!failed()) {
    try {
      flush();
    } catch (const record::RecorderError& failure) {
      failure_ = failure.what();
    }
  }
  const bool recording_failed = failed();
  std::string status = end_status;
  std::string message = result.stability.message;
  if (recording_failed) {
    // back to the rows the last flush made durable: a row past it may be partly written
    for (Table* table : {&thermo_, &trajectories_, &contacts_})
      for (const Column& column : table->columns) {
        const hsize_t extent[2] = {table->durable_rows, column.width};
        H5Dset_extent(column.dataset.get(), extent);
      }
    status = end_failed;
    message = end_status == end_failed ? "recording failed: " + failure_
                                       : "recording failed (run ended " + end_status + "): " + failure_;
  }
  const hid_t root = file_.get();
  try {
    h5::rewrite_fixed_string_attribute(root, "end_time", end_time, context);
    h5::rewrite_fixed_string_attribute(root, "blowup_message", message, context);
    h5::rewrite_uint64_attribute(root, "blowup_step", result.stability.ok() ? 0 : result.stability.step,
                                 context);
    h5::rewrite_uint64_attribute(root, "steps_done", result.steps_done, context);
    // The status goes last: a file that says "completed" has the rest of the end attributes too.
    h5::rewrite_fixed_string_attribute(root, "end_status", status, context);
  } catch (const record::RecorderError& failure) {
    failure_ += (failure_.empty() ? "" : "; ") + std::string(failure.what());
  }
  for (Table* table : {&thermo_, &trajectories_, &contacts_})
    for (Column& column : table->columns) column.dataset.close();
  if (file_.close() < 0)
    failure_ += (failure_.empty() ? "" : "; ") + context + ": H5Fclose failed: " + h5::take_error_stack();
  if (recording_failed) h5::extend_to_allocation(path_, failure_);
  if (const std::string replaced = lock_.replaced_file_message(path_, context); !replaced.empty())
    failure_ += (failure_.empty() ? "" : "; ") + replaced;
  if (failed()) throw record::RecorderError(failure_);
}

}  // namespace pressrig::dem_scene
