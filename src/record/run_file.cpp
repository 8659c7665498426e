#include "record/run_file.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "record/file_layout.hpp"
#include "record/h5_attributes.hpp"
#include "record/h5_handle.hpp"
#include "record/h5_read.hpp"

namespace pressrig::record {

namespace {

using h5::check_status;
using h5::Handle;

std::string six_digits(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

std::string context_of(const std::string& path) {
  return "run file '" + path + "'";
}

std::map<std::string, std::string> read_run_attributes(hid_t file, const std::string& context) {
  auto attributes = h5::read_attributes(file, context);
  const auto format = attributes.find("format");
  if (format == attributes.end())
    throw RecorderError(context + ": not a pressrig run file (no root attribute 'format')");
  if (format->second != layout::format_name)
    throw RecorderError(context + ": not a pressrig run file (format is '" + format->second +
                        "', expected '" + layout::format_name + "')");
  h5::check_format_version(attributes, layout::format_version, context);
  // How the run ended is what a reader is told first; a file that does not say is damaged, not "completed".
  const std::string end = attributes.count("end_status") ? attributes.at("end_status") : "";
  bool known = end == layout::running_status;
  for (const EndStatus status :
       {EndStatus::completed, EndStatus::aborted, EndStatus::limit_tripped, EndStatus::failed})
    known = known || end == to_string(status);
  if (!known)
    throw RecorderError(context + ": damaged file: end_status '" + end +
                        "' is none of completed, aborted, limit_tripped, failed, running");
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
  // What a protocol can give (docs/protocol-format.md): a file holding anything else was damaged or edited,
  // and would print as a 300-digit volume fraction or a load amplitude without a unit.
  const auto check = [&](const char* name, double value, bool required) {
    const bool ok = std::isfinite(value) && (required ? value > 0.0 : value >= 0.0);
    if (!ok)
      throw RecorderError(context + ": damaged file: /sample/" + name + " is " + six_digits(value) +
                          (required ? ", not a length > 0" : ", neither > 0 nor 0 (unknown)"));
  };
  check("cup_diameter", sample.cup_diameter, true);
  check("height", sample.height, true);
  check("grain_diameter", sample.grain_diameter, false);
  check("mass", sample.mass, false);
  check("density", sample.density, false);
  if (!std::isfinite(sample.area()))
    throw RecorderError(context + ": damaged file: /sample/cup_diameter " + six_digits(sample.cup_diameter) +
                        " m gives no finite area");
  if (sample.mass > 0.0 && sample.density > 0.0 && !(sample.volume_fraction(sample.height) < 1.0))
    throw RecorderError(context + ": damaged file: /sample/mass and /density give a volume fraction of " +
                        six_digits(sample.volume_fraction(sample.height)) + " at the fill height");
  const auto attributes = h5::read_attributes(group.get(), where);
  if (const auto material = attributes.find("material"); material != attributes.end())
    sample.material = material->second;
  return sample;
}

template <std::size_t N>
std::string fixed_text(const char (&field)[N]) {
  return std::string(field, strnlen(field, N));
}

// All rows of the table `dataset` (named `where` in messages).
template <typename Record>
std::vector<Record> read_all_rows(hid_t dataset, hid_t type, const std::string& where) {
  std::vector<Record> rows;
  h5::read_rows(dataset, type, 0, h5::extent_of(dataset, where), rows, where);
  return rows;
}

template <typename Record>
std::vector<Record> read_table(hid_t file, const char* name, hid_t type, const std::string& context) {
  const std::string where = context + " dataset '" + name + "'";
  Handle dataset = h5::checked_dataset(H5Dopen2(file, name, H5P_DEFAULT), where, "H5Dopen2");
  return read_all_rows<Record>(dataset.get(), type, where);
}

std::vector<PlanRow> read_plan(hid_t file, const std::string& context) {
  const std::string where = context + " dataset '" + layout::plan_dataset + "'";
  Handle dataset = h5::checked_dataset(H5Dopen2(file, layout::plan_dataset, H5P_DEFAULT), where, "H5Dopen2");
  // files from before 2026-12-24 have no rates and no relative flag, which the read leaves as the record's
  // zeros: their rates are unknown, not 0 Hz
  Handle file_type = h5::checked_type(H5Dget_type(dataset.get()), where, "H5Dget_type");
  const bool has_rates = H5Tget_member_index(file_type.get(), "stream_rate") >= 0;
  Handle type = layout::plan_type();
  std::vector<PlanRow> plan;
  for (const auto& record : read_all_rows<layout::PlanRecord>(dataset.get(), type.get(), where)) {
    plan.push_back(PlanRow{record.index, fixed_text(record.name), fixed_text(record.kind),
                           fixed_text(record.control), record.target, record.rate, record.mean,
                           record.amplitude, record.frequency, record.cycles, record.duration,
                           record.target_is_relative != 0, record.sample_rate, record.stream_rate});
    if (!has_rates)
      plan.back().sample_rate = plan.back().stream_rate = std::numeric_limits<double>::quiet_NaN();
  }
  return plan;
}

// The events up to the first that was never written: every event has a kind, and rows of zeros, as a file
// extended past its damage reads, have none. Nothing else is asked of them: their times need not rise (an
// abort is stamped with the last sample's time, which can precede a stage_start of the same poll) and a frame
// may send a time that is not a number. `unwritten` gets the rest's count.
std::vector<EventRow> read_events(hid_t file, const std::string& context, std::uint64_t& unwritten) {
  Handle type = layout::event_type();
  std::vector<EventRow> events;
  const auto records = read_table<layout::EventRecord>(file, layout::events_dataset, type.get(), context);
  for (const auto& record : records) {
    EventRow event{record.time, fixed_text(record.kind), record.stage, fixed_text(record.message)};
    if (event.kind.empty()) break;
    events.push_back(std::move(event));
  }
  unwritten = records.size() - events.size();
  return events;
}

// Appends to `samples` the rows written since it was last read. The datasets are extended one after the other
// and a crash or a reader's timing can catch them at different lengths, or extended but not yet filled (the
// fill values): only the prefix that every column has, up to the first unwritten row, is taken. A row is
// written when it holds no fill value and comes after the row before it: its sequence number greater, its
// time no earlier (rows of zeros, as a damaged file extended by `truncate -s` reads, do not). Returns the
// rows the longest dataset holds, so that a finished file whose columns differ in length counts as damaged.
std::uint64_t read_new_samples(hid_t file, const std::string& context, SampleColumns& samples) {
  const std::string group_where = context + " group '/data'";
  Handle group = h5::checked_group(H5Gopen2(file, layout::data_group, H5P_DEFAULT), group_where, "H5Gopen2");
  std::array<Handle, layout::column_count> datasets;
  hsize_t rows = std::numeric_limits<hsize_t>::max();
  hsize_t longest = 0;
  for (std::size_t i = 0; i < layout::column_count; ++i) {
    const std::string where = context + " dataset '/data/" + layout::columns[i].name + "'";
    datasets[i] =
        h5::checked_dataset(H5Dopen2(group.get(), layout::columns[i].name, H5P_DEFAULT), where, "H5Dopen2");
    const hsize_t extent = h5::extent_of(datasets[i].get(), where);
    // Also a column the read below leaves alone, being longer than the others, is checked against the file.
    const bool narrow = layout::columns[i].type == layout::ColumnType::uint32;
    h5::check_rows_fit_the_file(datasets[i].get(), 0, extent, narrow ? sizeof(std::uint32_t) : sizeof(double),
                                where);
    rows = std::min(rows, extent);
    longest = std::max(longest, extent);
  }
  const hsize_t first = samples.size();
  if (rows <= first) return longest;
  const hsize_t count = rows - first;

  SampleColumns fresh;
  std::array<std::vector<double>*, 6> doubles{&fresh.time,   &fresh.position, &fresh.load,
                                              &fresh.stress, &fresh.strain,   &fresh.setpoint};
  for (std::size_t i = 0; i < doubles.size(); ++i)
    h5::read_rows(datasets[i].get(), H5T_NATIVE_DOUBLE, first, count, *doubles[i],
                  context + " dataset '/data/" + layout::columns[i].name + "'");
  h5::read_rows(datasets[6].get(), H5T_NATIVE_UINT32, first, count, fresh.stage,
                context + " dataset '/data/stage'");
  h5::read_rows(datasets[7].get(), H5T_NATIVE_UINT64, first, count, fresh.sequence,
                context + " dataset '/data/sequence'");

  std::size_t written = 0;
  const auto follows = [&](std::size_t row) {
    if (row == 0 && samples.size() == 0) return true;
    const std::uint64_t sequence = row > 0 ? fresh.sequence[row - 1] : samples.sequence.back();
    const double time = row > 0 ? fresh.time[row - 1] : samples.time.back();
    return fresh.sequence[row] > sequence && fresh.time[row] >= time;
  };
  while (written < count && !std::isnan(fresh.time[written]) &&
         fresh.stage[written] != layout::unwritten_stage &&
         fresh.sequence[written] != layout::unwritten_sequence && follows(written))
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
  return longest;
}

}  // namespace

RunFile RunFile::open(const std::string& path) {
  h5::silence_error_printing();
  const std::string context = context_of(path);
  Handle file = h5::open_for_reading(path, context);
  RunFile run;
  run.path_ = path;
  run.attributes_ = read_run_attributes(file.get(), context);
  run.sample_ = read_sample(file.get(), context);
  run.plan_ = read_plan(file.get(), context);
  run.events_ = read_events(file.get(), context, run.unwritten_events_);
  run.dataset_rows_ = read_new_samples(file.get(), context, run.samples_);
  return run;
}

void RunFile::refresh() {
  h5::silence_error_printing();
  const std::string context = context_of(path_);
  // A fresh open sees everything the writer has flushed; the end attributes and events may have changed too.
  Handle file = h5::open_for_reading(path_, context, true);
  attributes_ = read_run_attributes(file.get(), context);
  events_ = read_events(file.get(), context, unwritten_events_);
  dataset_rows_ = read_new_samples(file.get(), context, samples_);
}

std::string RunFile::attribute(const std::string& name) const {
  const auto found = attributes_.find(name);
  return found == attributes_.end() ? std::string() : found->second;
}

}  // namespace pressrig::record
