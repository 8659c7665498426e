// Private to pressrig_record: the names, sizes and row types of the run file layout shared by the writer and the
// reader. docs/file-format.md is the user-facing description of the same layout; keep the two in step.
//
// Lifecycle: constants and plain structs; the HDF5 types are built on demand by whichever thread needs them.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "record/h5_handle.hpp"

namespace pressrig::record::layout {

inline constexpr const char* format_name = "pressrig-run";
inline constexpr std::int64_t format_version = 1;
inline constexpr const char* running_status = "running";

// Rows per chunk of every /data dataset: 16384 float64 = 128 KiB, large enough for sequential throughput and
// small enough to sit in HDF5's default 1 MiB per-dataset chunk cache.
inline constexpr std::size_t sample_chunk_rows = 16384;
inline constexpr std::size_t event_chunk_rows = 256;

// Fixed-length strings (bytes including the terminating null): SWMR-safe and rewritable in place.
inline constexpr std::size_t event_kind_bytes = 16;
inline constexpr std::size_t event_message_bytes = 256;
inline constexpr std::size_t plan_name_bytes = 256;
inline constexpr std::size_t plan_word_bytes = 16;
inline constexpr std::size_t end_status_bytes = 32;
inline constexpr std::size_t end_message_bytes = 1024;
inline constexpr std::size_t end_time_bytes = 40;

inline constexpr const char* sample_group = "/sample";
inline constexpr const char* data_group = "/data";
inline constexpr const char* plan_dataset = "/plan";
inline constexpr const char* events_dataset = "/events";

enum class ColumnType { float64, uint32, uint64 };

struct Column {
  const char* name;
  ColumnType type;
  const char* units;
  const char* long_name;
};

inline constexpr std::size_t column_count = 8;
// Order is the order of SampleColumns and of the writer's block.
inline constexpr std::array<Column, column_count> columns{{
    {"time", ColumnType::float64, "s", "time on the frame's clock since activation"},
    {"position", ColumnType::float64, "m", "crosshead position, positive into the specimen"},
    {"load", ColumnType::float64, "N", "compressive load"},
    {"stress", ColumnType::float64, "Pa", "compressive stress: load / sample area"},
    {"strain", ColumnType::float64, "1", "compressive strain over the sample height"},
    {"setpoint", ColumnType::float64,
     "control unit of the sample's stage: m (position), N (load, stress), 1 (strain); see /plan control",
     "setpoint of the frame's control loop"},
    {"stage", ColumnType::uint32, "1", "index of the stage in /plan"},
    {"sequence", ColumnType::uint64, "1", "frame sample sequence number"},
}};

// Fill values of rows that a reader may see extended but not yet written (or lost in a crash): time is never
// NaN and the integers never reach these values in a real sample, so a reader cuts the table there.
inline constexpr std::uint32_t unwritten_stage = UINT32_MAX;
inline constexpr std::uint64_t unwritten_sequence = UINT64_MAX;

struct EventRecord {
  double time;
  char kind[event_kind_bytes];
  std::int32_t stage;
  char message[event_message_bytes];
};

struct PlanRecord {
  std::uint32_t index;
  char name[plan_name_bytes];
  char kind[plan_word_bytes];
  char control[plan_word_bytes];
  double target;
  double rate;
  double mean;
  double amplitude;
  double frequency;
  std::uint64_t cycles;
  double duration;
  // 1 when `target` is an increment from the setpoint at the stage's start (a `by` step), 0 when absolute
  std::uint8_t target_is_relative;
  double sample_rate;  // Hz: the samples the file keeps (NaN: log-spaced in time)
  double stream_rate;  // Hz: the frame's stream, one `sequence` number per sample
};

// Compound types matching the records, used both in memory and in the file.
h5::Handle event_type();
h5::Handle plan_type();
h5::Handle fixed_string_type(std::size_t bytes);
hid_t native_type(ColumnType type);

}  // namespace pressrig::record::layout
