#include "record/file_layout.hpp"

#include <cstddef>

namespace pressrig::record::layout {

namespace {
const char* const context = "run file layout";

void insert(hid_t compound, const char* name, std::size_t offset, hid_t type) {
  h5::check_status(H5Tinsert(compound, name, offset, type), context, "H5Tinsert");
}
}  // namespace

h5::Handle fixed_string_type(std::size_t bytes) {
  h5::Handle type = h5::checked_type(H5Tcopy(H5T_C_S1), context, "H5Tcopy");
  h5::check_status(H5Tset_size(type.get(), bytes), context, "H5Tset_size");
  h5::check_status(H5Tset_cset(type.get(), H5T_CSET_UTF8), context, "H5Tset_cset");
  h5::check_status(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), context, "H5Tset_strpad");
  return type;
}

hid_t native_type(ColumnType type) {
  switch (type) {
    case ColumnType::float64: return H5T_NATIVE_DOUBLE;
    case ColumnType::uint32: return H5T_NATIVE_UINT32;
    case ColumnType::uint64: return H5T_NATIVE_UINT64;
  }
  return H5T_NATIVE_DOUBLE;
}

h5::Handle event_type() {
  h5::Handle type = h5::checked_type(H5Tcreate(H5T_COMPOUND, sizeof(EventRecord)), context, "H5Tcreate");
  h5::Handle kind = fixed_string_type(event_kind_bytes);
  h5::Handle message = fixed_string_type(event_message_bytes);
  insert(type.get(), "time", offsetof(EventRecord, time), H5T_NATIVE_DOUBLE);
  insert(type.get(), "kind", offsetof(EventRecord, kind), kind.get());
  insert(type.get(), "stage", offsetof(EventRecord, stage), H5T_NATIVE_INT32);
  insert(type.get(), "message", offsetof(EventRecord, message), message.get());
  return type;
}

h5::Handle plan_type() {
  h5::Handle type = h5::checked_type(H5Tcreate(H5T_COMPOUND, sizeof(PlanRecord)), context, "H5Tcreate");
  h5::Handle name = fixed_string_type(plan_name_bytes);
  h5::Handle word = fixed_string_type(plan_word_bytes);
  insert(type.get(), "index", offsetof(PlanRecord, index), H5T_NATIVE_UINT32);
  insert(type.get(), "name", offsetof(PlanRecord, name), name.get());
  insert(type.get(), "kind", offsetof(PlanRecord, kind), word.get());
  insert(type.get(), "control", offsetof(PlanRecord, control), word.get());
  insert(type.get(), "target", offsetof(PlanRecord, target), H5T_NATIVE_DOUBLE);
  insert(type.get(), "rate", offsetof(PlanRecord, rate), H5T_NATIVE_DOUBLE);
  insert(type.get(), "mean", offsetof(PlanRecord, mean), H5T_NATIVE_DOUBLE);
  insert(type.get(), "amplitude", offsetof(PlanRecord, amplitude), H5T_NATIVE_DOUBLE);
  insert(type.get(), "frequency", offsetof(PlanRecord, frequency), H5T_NATIVE_DOUBLE);
  insert(type.get(), "cycles", offsetof(PlanRecord, cycles), H5T_NATIVE_UINT64);
  insert(type.get(), "duration", offsetof(PlanRecord, duration), H5T_NATIVE_DOUBLE);
  insert(type.get(), "target_is_relative", offsetof(PlanRecord, target_is_relative), H5T_NATIVE_UINT8);
  insert(type.get(), "sample_rate", offsetof(PlanRecord, sample_rate), H5T_NATIVE_DOUBLE);
  insert(type.get(), "stream_rate", offsetof(PlanRecord, stream_rate), H5T_NATIVE_DOUBLE);
  return type;
}

}  // namespace pressrig::record::layout
