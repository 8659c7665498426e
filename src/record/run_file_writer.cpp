#include "record/run_file_writer.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "record/h5_attributes.hpp"
#include "record/h5_extendible.hpp"

namespace pressrig::record {

namespace {

using h5::check_status;
using h5::Handle;

void copy_fixed(char* destination, std::size_t bytes, const std::string& text) {
  const std::string fitted = h5::truncate_utf8(text, bytes - 1);
  std::memset(destination, 0, bytes);
  std::memcpy(destination, fitted.data(), fitted.size());
}

void write_scalar(hid_t group, const char* name, double value, const char* units, const std::string& context) {
  const std::string where = context + " dataset '" + name + "'";
  Handle space = h5::checked_dataspace(H5Screate(H5S_SCALAR), where, "H5Screate");
  Handle dataset = h5::checked_dataset(
      H5Dcreate2(group, name, H5T_NATIVE_DOUBLE, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), where,
      "H5Dcreate2");
  check_status(H5Dwrite(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value), where,
               "H5Dwrite");
  h5::write_string_attribute(dataset.get(), "units", units, where);
}

void write_root_attributes(hid_t file, const protocol::StagePlan& plan, const RunMetadata& meta,
                           const std::string& context) {
  h5::write_string_attribute(file, "format", layout::format_name, context);
  h5::write_int64_attribute(file, "format_version", layout::format_version, context);
  h5::write_string_attribute(file, "software_version", meta.software_version, context);
  h5::write_string_attribute(file, "start_time_utc", meta.start_time_utc, context);
  h5::write_string_attribute(file, "press", meta.press, context);
  h5::write_string_attribute(file, "press_uri", meta.press_uri, context);
  h5::write_string_attribute(file, "specimen_model", meta.specimen_model, context);
  if (meta.seed) h5::write_uint64_attribute(file, "seed", *meta.seed, context);
  if (!meta.speed.empty()) h5::write_string_attribute(file, "speed", meta.speed, context);
  if (!meta.specimen_model.empty()) {
    h5::write_string_attribute(file, "specimen_parameters", meta.specimen_parameters, context);
    h5::write_string_attribute(file, "specimen_overrides", meta.specimen_overrides, context);
  }
  h5::write_string_attribute(file, "protocol_name", plan.name, context);
  h5::write_string_attribute(file, "protocol_path", plan.source_path, context);
  h5::write_string_attribute(file, "protocol_text", plan.source_text, context);
  h5::write_string_attribute(file, "protocol_sha256", plan.source_sha256, context);
  h5::write_int64_attribute(file, "protocol_extends", static_cast<std::int64_t>(plan.base_sources.size()), context);
  for (std::size_t i = 0; i < plan.base_sources.size(); ++i) {
    const std::string prefix = "protocol_base" + std::to_string(i + 1) + "_";
    h5::write_string_attribute(file, prefix + "path", plan.base_sources[i].path, context);
    h5::write_string_attribute(file, prefix + "text", plan.base_sources[i].text, context);
    h5::write_string_attribute(file, prefix + "sha256", plan.base_sources[i].sha256, context);
  }
  std::string overrides;
  for (const auto& [name, value] : plan.parameter_overrides) overrides += name + "=" + value + "\n";
  h5::write_string_attribute(file, "protocol_overrides", overrides, context);
  // Created now with room for their final values: SWMR write mode forbids creating attributes later.
  h5::write_fixed_string_attribute(file, "end_status", layout::running_status, layout::end_status_bytes, context);
  h5::write_fixed_string_attribute(file, "end_message", "", layout::end_message_bytes, context);
  h5::write_fixed_string_attribute(file, "end_time_utc", "", layout::end_time_bytes, context);
}

void write_sample_group(hid_t file, const protocol::Sample& sample, const std::string& context) {
  const std::string where = context + " group '/sample'";
  Handle group = h5::checked_group(H5Gcreate2(file, layout::sample_group, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                                   where, "H5Gcreate2");
  h5::write_string_attribute(group.get(), "NX_class", "NXsample", where);
  h5::write_string_attribute(group.get(), "material", sample.material, where);
  write_scalar(group.get(), "cup_diameter", sample.cup_diameter, "m", where);
  write_scalar(group.get(), "height", sample.height, "m", where);
  write_scalar(group.get(), "grain_diameter", sample.grain_diameter, "m", where);
  write_scalar(group.get(), "mass", sample.mass, "kg", where);
  write_scalar(group.get(), "density", sample.density, "kg/m^3", where);
  write_scalar(group.get(), "area", sample.area(), "m^2", where);
}

layout::PlanRecord plan_record(const protocol::PlannedStage& stage) {
  layout::PlanRecord row{};
  row.index = stage.index;
  copy_fixed(row.name, sizeof row.name, stage.name);
  copy_fixed(row.kind, sizeof row.kind, protocol::to_string(stage.kind));
  copy_fixed(row.control, sizeof row.control, protocol::to_string(stage.control));
  row.target = stage.segment.target;
  row.rate = stage.segment.rate;
  row.mean = stage.segment.mean;
  row.amplitude = stage.segment.amplitude;
  row.frequency = stage.segment.frequency;
  row.cycles = stage.segment.cycles;
  row.duration = stage.segment.duration;
  row.target_is_relative = stage.segment.target_is_relative ? 1 : 0;
  row.sample_rate =
      stage.acquisition.log_spaced ? std::numeric_limits<double>::quiet_NaN() : stage.acquisition.rate;
  row.stream_rate = stage.acquisition.stream_rate();
  return row;
}

void write_plan(hid_t file, const protocol::StagePlan& plan, const std::string& context) {
  const std::string where = context + " dataset '/plan'";
  std::vector<layout::PlanRecord> rows;
  rows.reserve(plan.stages.size());
  for (const auto& stage : plan.stages) rows.push_back(plan_record(stage));
  const hsize_t size = rows.size();
  Handle type = layout::plan_type();
  Handle space = h5::checked_dataspace(H5Screate_simple(1, &size, nullptr), where, "H5Screate_simple");
  Handle dataset = h5::checked_dataset(
      H5Dcreate2(file, layout::plan_dataset, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), where,
      "H5Dcreate2");
  if (!rows.empty())
    check_status(H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data()), where, "H5Dwrite");
  const char* mode_units = "unit of the frame mode the stage runs in: m (position), N (load and stress: stress "
                           "targets are converted to load with the sample area), 1 (strain); NaN when unused";
  h5::write_string_attribute(dataset.get(), "description", "one row per stage of the compiled plan", where);
  h5::write_string_attribute(dataset.get(), "target_units", mode_units, where);
  h5::write_string_attribute(dataset.get(), "mean_units", mode_units, where);
  h5::write_string_attribute(dataset.get(), "amplitude_units", mode_units, where);
  h5::write_string_attribute(dataset.get(), "rate_units", "frame mode unit per second: m/s, N/s or 1/s", where);
  h5::write_string_attribute(dataset.get(), "frequency_units", "Hz", where);
  h5::write_string_attribute(dataset.get(), "cycles_units", "1 (0 = bounded by duration or conditions only)", where);
  h5::write_string_attribute(dataset.get(), "duration_units", "s (NaN = no time bound)", where);
  h5::write_string_attribute(dataset.get(), "sample_rate_units", "Hz (NaN = log-spaced in time)", where);
  h5::write_string_attribute(dataset.get(), "stream_rate_units", "Hz", where);
}

const void* fill_value(layout::ColumnType type) {
  static const double nan = std::numeric_limits<double>::quiet_NaN();
  static const std::uint32_t stage = layout::unwritten_stage;
  static const std::uint64_t sequence = layout::unwritten_sequence;
  switch (type) {
    case layout::ColumnType::float64: return &nan;
    case layout::ColumnType::uint32: return &stage;
    case layout::ColumnType::uint64: return &sequence;
  }
  return nullptr;
}

const void* column_data(const SampleBlock& block, std::size_t column, std::size_t first) {
  switch (column) {
    case 0: return block.time() + first;
    case 1: return block.position() + first;
    case 2: return block.load() + first;
    case 3: return block.stress() + first;
    case 4: return block.strain() + first;
    case 5: return block.setpoint() + first;
    case 6: return block.stage() + first;
    default: return block.sequence() + first;
  }
}

}  // namespace

std::unique_ptr<RunFileWriter> RunFileWriter::create(const std::string& path, const protocol::StagePlan& plan,
                                                     const RunMetadata& meta, ExistingFile existing) {
  h5::silence_error_printing();
  const std::string context = "run file '" + path + "'";
  std::unique_ptr<RunFileWriter> writer(new RunFileWriter(path));

  writer->file_ = h5::create_file(path, context, writer->lock_, existing);
  // A file whose layout is half written (a full disk shows first in H5Fstart_swmr_write, which flushes it
  // all) is no HDF5 file a reader opens, and a second try without --overwrite refused it as existing.
  try {
    writer->write_layout(plan, meta, context);
  } catch (...) {
    writer->discard_new_file();
    throw;
  }
  return writer;
}

void RunFileWriter::discard_new_file() {
  for (auto& column : columns_) column.close();
  events_.close();
  file_.close();
  // Created here, or truncated by --overwrite (its old run is gone either way); not one that replaced it.
  if (lock_.names_the_file_at(path_)) std::remove(path_.c_str());  // under the lock, which is released after
}

void RunFileWriter::write_layout(const protocol::StagePlan& plan, const RunMetadata& meta,
                                 const std::string& context) {
  const hid_t file = file_.get();
  write_root_attributes(file, plan, meta, context);
  write_sample_group(file, plan.sample, context);
  write_plan(file, plan, context);

  const std::string data_where = context + " group '/data'";
  Handle data = h5::checked_group(H5Gcreate2(file, layout::data_group, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                                  data_where, "H5Gcreate2");
  h5::write_string_attribute(data.get(), "NX_class", "NXdata", data_where);
  h5::write_string_attribute(data.get(), "signal", "load", data_where);
  h5::write_string_attribute(data.get(), "axes", "time", data_where);
  for (std::size_t i = 0; i < layout::column_count; ++i) {
    const auto& column = layout::columns[i];
    const std::string where = context + " dataset '/data/" + column.name + "'";
    columns_[i] = h5::create_extendible(data.get(), column.name, layout::native_type(column.type),
                                        layout::sample_chunk_rows, fill_value(column.type), where);
    h5::write_string_attribute(columns_[i].get(), "units", column.units, where);
    h5::write_string_attribute(columns_[i].get(), "long_name", column.long_name, where);
  }

  const std::string events_where = context + " dataset '/events'";
  Handle event_type = layout::event_type();
  events_ = h5::create_extendible(file, "events", event_type.get(), layout::event_chunk_rows, nullptr,
                                  events_where);
  h5::write_string_attribute(events_.get(), "time_units", "s", events_where);
  h5::write_string_attribute(
      events_.get(), "description",
      "run events: kind is run_start, stage_start, stage_end, limit_trip, abort, pause, "
      "resume, press_event, error or run_end; stage is -1 when not tied to a stage",
      events_where);

  check_status(H5Fstart_swmr_write(file), context, "H5Fstart_swmr_write");
}

void RunFileWriter::append_columns(const SampleBlock& block, std::size_t first, std::size_t count) {
  // Time goes last: a reader that sees a row's time has the best chance of seeing the rest of the row too.
  for (std::size_t step = 0; step < layout::column_count; ++step) {
    const std::size_t i = (step + 1) % layout::column_count;
    const auto& column = layout::columns[i];
    h5::extend_and_write(columns_[i].get(), layout::native_type(column.type), rows_, count,
                         column_data(block, i, first),
                         "run file '" + path_ + "' dataset '/data/" + column.name + "'");
  }
  rows_ += count;
}

bool RunFileWriter::append(const SampleBlock& block, std::size_t first, std::size_t count, std::string& error) {
  if (count == 0) return true;
  try {
    append_columns(block, first, count);
    return true;
  } catch (const RecorderError& failure) {
    error = failure.what();
    return false;
  }
}

void RunFileWriter::append_event_rows(const std::vector<RunEvent>& events) {
  std::vector<layout::EventRecord> rows(events.size());
  for (std::size_t i = 0; i < events.size(); ++i) {
    rows[i].time = events[i].time;
    copy_fixed(rows[i].kind, sizeof rows[i].kind, to_string(events[i].kind));
    rows[i].stage = events[i].stage;
    copy_fixed(rows[i].message, sizeof rows[i].message, events[i].message);
  }
  Handle type = layout::event_type();
  h5::extend_and_write(events_.get(), type.get(), event_rows_, rows.size(), rows.data(),
                       "run file '" + path_ + "' dataset '/events'");
  event_rows_ += rows.size();
}

bool RunFileWriter::append(const std::vector<RunEvent>& events, std::string& error) {
  if (events.empty()) return true;
  try {
    append_event_rows(events);
    return true;
  } catch (const RecorderError& failure) {
    error = failure.what();
    return false;
  }
}

bool RunFileWriter::flush(std::string& error) {
  for (const auto& column : columns_) {
    if (H5Dflush(column.get()) < 0) {
      error = "run file '" + path_ + "': H5Dflush failed: " + h5::take_error_stack();
      return false;
    }
  }
  // The samples are durable now, whatever becomes of the events' flush (a full disk refusing its chunk cut
  // every sample of a fast run back to the flush before: 0 of 1046).
  durable_rows_ = rows_;
  if (H5Dflush(events_.get()) < 0) {
    error = "run file '" + path_ + "': H5Dflush of '/events' failed: " + h5::take_error_stack();
    return false;
  }
  durable_event_rows_ = event_rows_;
  return true;
}

void RunFileWriter::cut_to_durable_rows(std::string& error) {
  const hsize_t rows = durable_rows_;
  const hsize_t events = durable_event_rows_;
  bool ok = true;
  for (const auto& column : columns_) ok = H5Dset_extent(column.get(), &rows) >= 0 && ok;
  ok = H5Dset_extent(events_.get(), &events) >= 0 && ok;
  if (!ok) {
    if (!error.empty()) error += "; ";
    error += "run file '" + path_ + "': could not cut the datasets back to the last flush: " + h5::take_error_stack();
  }
}

void RunFileWriter::write_end_attributes(const std::string& end_status, const std::string& end_message,
                                         const std::string& end_time_utc) {
  const std::string context = "run file '" + path_ + "'";
  const hid_t file = file_.get();
  h5::rewrite_fixed_string_attribute(file, "end_message", end_message, context);
  h5::rewrite_fixed_string_attribute(file, "end_time_utc", end_time_utc, context);
  // The status goes last: a file that says "completed" has its message and time too.
  h5::rewrite_fixed_string_attribute(file, "end_status", end_status, context);
}

bool RunFileWriter::finish(const std::string& end_status, const std::string& end_message,
                           const std::string& end_time_utc, bool recording_failed, std::string& error) {
  h5::silence_error_printing();
  if (!file_.valid()) {
    error = "run file '" + path_ + "': already closed";
    return false;
  }
  bool ok = true;
  if (recording_failed) {
    cut_to_durable_rows(error);
  } else {
    ok = flush(error);
  }
  try {
    write_end_attributes(end_status, end_message, end_time_utc);
  } catch (const RecorderError& failure) {
    if (!error.empty()) error += "; ";
    error += failure.what();
    ok = false;
  }
  for (auto& column : columns_) column.close();
  events_.close();
  if (file_.close() < 0) {
    if (!error.empty()) error += "; ";
    error += "run file '" + path_ + "': H5Fclose failed: " + h5::take_error_stack();
    ok = false;
  }
  if (recording_failed) h5::extend_to_allocation(path_, error);
  if (const std::string replaced = lock_.replaced_file_message(path_, "run file '" + path_ + "'");
      !replaced.empty()) {
    error += (error.empty() ? "" : "; ") + replaced;
    moved_ = lock_.file_still_linked();
    removed_ = !moved_;
    if (removed_) durable_rows_ = 0;  // no file holds this run's samples any more
    ok = false;
  }
  return ok && !recording_failed;
}

}  // namespace pressrig::record
