#include "record/run_file.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "record/file_layout.hpp"
#include "record/h5_attributes.hpp"
#include "record/h5_handle.hpp"
#include "record/superblock.hpp"

namespace pressrig::record {

namespace {

using h5::check_status;
using h5::Handle;

std::string context_of(const std::string& path) {
  return "RunFile: '" + path + "'";
}

constexpr unsigned swmr_metadata_read_attempts = 20;

// SWMR read first: it is the only mode that opens a file whose writer is still running or was killed (the
// superblock still says "open for writing"); plain read-only covers files written without SWMR.
Handle open_file(const std::string& path) {
  const std::string context = context_of(path);
  std::error_code ignored;
  if (!std::filesystem::exists(path, ignored)) throw RecorderError(context + ": no such file");
  if (std::filesystem::is_directory(path, ignored)) throw RecorderError(context + ": is a directory");
  // A SWMR reader retries a metadata block whose checksum fails, in case it caught the writer mid-update,
  // sleeping twice as long before each retry: with HDF5's default of 100 attempts a corrupt block kept
  // inspect waiting for good (killed after 20 s). With 20, such a file is refused at once (inspect exits 5 in
  // 0.03 s), and the live-reading tests, which follow a writer through its updates, still pass.
  const Handle access(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  check_status(H5Pset_metadata_read_attempts(access.get(), swmr_metadata_read_attempts), context,
               "H5Pset_metadata_read_attempts");
  hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, access.get());
  if (id < 0) {
    const std::string swmr_error = h5::take_error_stack();
    id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (id < 0) {
      h5::take_error_stack();
      const auto size = std::filesystem::file_size(path, ignored);
      const std::uint64_t allocated = superblock_end_of_file(path);
      if (!ignored && size < allocated)
        throw RecorderError(context + ": truncated: the file is " + std::to_string(size) +
                            " bytes but HDF5 allocated " + std::to_string(allocated) +
                            " (a write failed, e.g. on a full disk); `truncate -s " +
                            std::to_string(allocated) + "` on it makes it readable");
      throw RecorderError(context + ": not a readable HDF5 file (H5Fopen failed: " + swmr_error + ")");
    }
  }
  return Handle(id, H5Fclose);
}

std::map<std::string, std::string> read_run_attributes(hid_t file, const std::string& context) {
  auto attributes = h5::read_attributes(file, context);
  const auto format = attributes.find("format");
  if (format == attributes.end())
    throw RecorderError(context + ": not a pressrig run file (no root attribute 'format')");
  if (format->second != layout::format_name)
    throw RecorderError(context + ": not a pressrig run file (format is '" + format->second +
                        "', expected '" + layout::format_name + "')");
  return attributes;
}

double read_scalar(hid_t group, const char* name, const std::string& context) {
  const std::string where = context + " dataset '/sample/" + name + "'";
  Handle dataset = h5::checked_dataset(H5Dopen2(group, name, H5P_DEFAULT), where, "H5Dopen2");
  double value = 0.0;
  check_status(H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value), where,
               "H5Dread");
  return value;
}

protocol::Sample read_sample(hid_t file, const std::string& context) {
  const std::string where = context + " group '/sample'";
  Handle group = h5::checked_group(H5Gopen2(file, layout::sample_group, H5P_DEFAULT), where, "H5Gopen2");
  protocol::Sample sample;
  sample.cup_diameter = read_scalar(group.get(), "cup_diameter", context);
  sample.height = read_scalar(group.get(), "height", context);
  sample.grain_diameter = read_scalar(group.get(), "grain_diameter", context);
  sample.mass = read_scalar(group.get(), "mass", context);
  sample.density = read_scalar(group.get(), "density", context);
  const auto attributes = h5::read_attributes(group.get(), where);
  if (const auto material = attributes.find("material"); material != attributes.end())
    sample.material = material->second;
  return sample;
}

template <std::size_t N>
std::string fixed_text(const char (&field)[N]) {
  return std::string(field, strnlen(field, N));
}

hsize_t extent_of(hid_t dataset, const std::string& where) {
  Handle space = h5::checked_dataspace(H5Dget_space(dataset), where, "H5Dget_space");
  hsize_t size = 0;
  if (H5Sget_simple_extent_ndims(space.get()) != 1)
    throw RecorderError(where + ": not a one-dimensional dataset");
  check_status(H5Sget_simple_extent_dims(space.get(), &size, nullptr), where, "H5Sget_simple_extent_dims");
  return size;
}

// Reads rows [first, first + count) of a one-dimensional dataset into `out` (resized to `count`).
// The datasets are not compressed, so a column cannot hold more rows than the file has bytes, beyond the few
// a writer killed between extending and filling it leaves (one flush, at most a few MB). A damaged extent of
// 2^40 rows would otherwise be allocated before the read fails.
void check_rows_fit_the_file(hid_t dataset, hsize_t first, hsize_t count, std::size_t row_bytes,
                             const std::string& where) {
  constexpr hsize_t unfilled_slack = 64ull << 20;
  const Handle file(H5Iget_file_id(dataset), H5Fclose);
  hsize_t file_bytes = 0;
  check_status(H5Fget_filesize(file.get(), &file_bytes), where, "H5Fget_filesize");
  const hsize_t limit = (file_bytes + unfilled_slack) / row_bytes;
  if (first > limit || count > limit - first)
    throw RecorderError(where + ": declares " + std::to_string(first + count) +
                        " rows, more than the file's " + std::to_string(file_bytes) +
                        " bytes can hold (a damaged file)");
}

template <typename T>
void read_rows(hid_t dataset, hid_t memory_type, hsize_t first, hsize_t count, std::vector<T>& out,
               const std::string& where) {
  check_rows_fit_the_file(dataset, first, count, sizeof(T), where);
  out.resize(count);
  if (count == 0) return;
  Handle file_space = h5::checked_dataspace(H5Dget_space(dataset), where, "H5Dget_space");
  check_status(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &first, nullptr, &count, nullptr), where,
               "H5Sselect_hyperslab");
  Handle memory_space =
      h5::checked_dataspace(H5Screate_simple(1, &count, nullptr), where, "H5Screate_simple");
  check_status(H5Dread(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, out.data()),
               where, "H5Dread");
}

template <typename Record>
std::vector<Record> read_table(hid_t file, const char* name, hid_t type, const std::string& context) {
  const std::string where = context + " dataset '" + name + "'";
  Handle dataset = h5::checked_dataset(H5Dopen2(file, name, H5P_DEFAULT), where, "H5Dopen2");
  std::vector<Record> rows;
  read_rows(dataset.get(), type, 0, extent_of(dataset.get(), where), rows, where);
  return rows;
}

std::vector<PlanRow> read_plan(hid_t file, const std::string& context) {
  Handle type = layout::plan_type();
  std::vector<PlanRow> plan;
  for (const auto& record : read_table<layout::PlanRecord>(file, layout::plan_dataset, type.get(), context)) {
    plan.push_back(PlanRow{record.index, fixed_text(record.name), fixed_text(record.kind),
                           fixed_text(record.control), record.target, record.rate, record.mean,
                           record.amplitude, record.frequency, record.cycles, record.duration});
  }
  return plan;
}

std::vector<EventRow> read_events(hid_t file, const std::string& context) {
  Handle type = layout::event_type();
  std::vector<EventRow> events;
  for (const auto& record :
       read_table<layout::EventRecord>(file, layout::events_dataset, type.get(), context))
    events.push_back(
        EventRow{record.time, fixed_text(record.kind), record.stage, fixed_text(record.message)});
  return events;
}

// Appends to `samples` the rows written since it was last read. The datasets are extended one after the other
// and a crash or a reader's timing can catch them at different lengths, or extended but not yet filled (the
// fill values): only the prefix that every column has, up to the first unwritten row, is taken.
void read_new_samples(hid_t file, const std::string& context, SampleColumns& samples) {
  const std::string group_where = context + " group '/data'";
  Handle group = h5::checked_group(H5Gopen2(file, layout::data_group, H5P_DEFAULT), group_where, "H5Gopen2");
  std::array<Handle, layout::column_count> datasets;
  hsize_t rows = std::numeric_limits<hsize_t>::max();
  for (std::size_t i = 0; i < layout::column_count; ++i) {
    const std::string where = context + " dataset '/data/" + layout::columns[i].name + "'";
    datasets[i] =
        h5::checked_dataset(H5Dopen2(group.get(), layout::columns[i].name, H5P_DEFAULT), where, "H5Dopen2");
    rows = std::min(rows, extent_of(datasets[i].get(), where));
  }
  const hsize_t first = samples.size();
  if (rows <= first) return;
  const hsize_t count = rows - first;

  SampleColumns fresh;
  std::array<std::vector<double>*, 6> doubles{&fresh.time,   &fresh.position, &fresh.load,
                                              &fresh.stress, &fresh.strain,   &fresh.setpoint};
  for (std::size_t i = 0; i < doubles.size(); ++i)
    read_rows(datasets[i].get(), H5T_NATIVE_DOUBLE, first, count, *doubles[i],
              context + " dataset '/data/" + layout::columns[i].name + "'");
  read_rows(datasets[6].get(), H5T_NATIVE_UINT32, first, count, fresh.stage,
            context + " dataset '/data/stage'");
  read_rows(datasets[7].get(), H5T_NATIVE_UINT64, first, count, fresh.sequence,
            context + " dataset '/data/sequence'");

  std::size_t written = 0;
  while (written < count && !std::isnan(fresh.time[written]) &&
         fresh.stage[written] != layout::unwritten_stage &&
         fresh.sequence[written] != layout::unwritten_sequence)
    ++written;
  auto append = [written](auto& to, auto& from) {
    from.resize(written);
    if (to.empty()) {
      to.swap(from);  // the first read of a file: no copy
    } else {
      to.insert(to.end(), from.begin(), from.end());
    }
  };
  append(samples.time, fresh.time);
  append(samples.position, fresh.position);
  append(samples.load, fresh.load);
  append(samples.stress, fresh.stress);
  append(samples.strain, fresh.strain);
  append(samples.setpoint, fresh.setpoint);
  append(samples.stage, fresh.stage);
  append(samples.sequence, fresh.sequence);
}

}  // namespace

RunFile RunFile::open(const std::string& path) {
  h5::silence_error_printing();
  const std::string context = context_of(path);
  Handle file = open_file(path);
  RunFile run;
  run.path_ = path;
  run.attributes_ = read_run_attributes(file.get(), context);
  run.sample_ = read_sample(file.get(), context);
  run.plan_ = read_plan(file.get(), context);
  run.events_ = read_events(file.get(), context);
  read_new_samples(file.get(), context, run.samples_);
  return run;
}

void RunFile::refresh() {
  h5::silence_error_printing();
  const std::string context = context_of(path_);
  // A fresh open sees everything the writer has flushed; the end attributes and events may have changed too.
  Handle file = open_file(path_);
  attributes_ = read_run_attributes(file.get(), context);
  events_ = read_events(file.get(), context);
  read_new_samples(file.get(), context, samples_);
}

std::string RunFile::attribute(const std::string& name) const {
  const auto found = attributes_.find(name);
  return found == attributes_.end() ? std::string() : found->second;
}

}  // namespace pressrig::record
