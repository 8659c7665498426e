#include "record/h5_attributes.hpp"

#include <cstdio>
#include <vector>

#include "record/h5_handle.hpp"
#include "record/run_recorder.hpp"

namespace pressrig::record::h5 {

namespace {

Handle scalar_space(const std::string& context) {
  return checked_dataspace(H5Screate(H5S_SCALAR), context, "H5Screate");
}

Handle string_type(std::size_t size, const std::string& context, H5T_cset_t cset = H5T_CSET_UTF8) {
  Handle type = checked_type(H5Tcopy(H5T_C_S1), context, "H5Tcopy");
  check_status(H5Tset_size(type.get(), size), context, "H5Tset_size");
  check_status(H5Tset_cset(type.get(), cset), context, "H5Tset_cset");
  check_status(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), context, "H5Tset_strpad");
  return type;
}

// `count` 0: a scalar.
void write_attribute(hid_t object, const std::string& name, hid_t file_type, hid_t memory_type,
                     const void* value, hsize_t count, const std::string& context) {
  const std::string where = context + " attribute '" + name + "'";
  Handle space = count == 0
                     ? scalar_space(where)
                     : checked_dataspace(H5Screate_simple(1, &count, nullptr), where, "H5Screate_simple");
  Handle attribute =
      checked_attribute(H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                        where, "H5Acreate2");
  check_status(H5Awrite(attribute.get(), memory_type, value), where, "H5Awrite");
}

void write_attribute(hid_t object, const std::string& name, hid_t type, const void* value,
                     const std::string& context) {
  write_attribute(object, name, type, type, value, 0, context);
}

std::string read_string_value(hid_t attribute, hid_t file_type, const std::string& where) {
  // In the file's character set: HDF5 converts neither way between ASCII (what C, MATLAB and h5py's byte
  // strings write) and UTF-8 (what pressrig writes), and ASCII is UTF-8 already.
  const H5T_cset_t cset = H5Tget_cset(file_type) == H5T_CSET_ASCII ? H5T_CSET_ASCII : H5T_CSET_UTF8;
  if (H5Tis_variable_str(file_type) > 0) {
    Handle memory_type = string_type(H5T_VARIABLE, where, cset);
    char* value = nullptr;
    check_status(H5Aread(attribute, memory_type.get(), &value), where, "H5Aread");
    std::string text = value != nullptr ? value : "";
    Handle space = checked_dataspace(H5Aget_space(attribute), where, "H5Aget_space");
    H5Dvlen_reclaim(memory_type.get(), space.get(), H5P_DEFAULT, &value);
    return text;
  }
  const std::size_t size = H5Tget_size(file_type);
  Handle memory_type = string_type(size + 1, where, cset);
  std::vector<char> buffer(size + 1, '\0');
  check_status(H5Aread(attribute, memory_type.get(), buffer.data()), where, "H5Aread");
  return std::string(buffer.data());
}

std::string read_number_value(hid_t attribute, hid_t file_type, const std::string& where) {
  if (H5Tget_class(file_type) == H5T_FLOAT) {
    double value = 0.0;
    check_status(H5Aread(attribute, H5T_NATIVE_DOUBLE, &value), where, "H5Aread");
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.17g", value);
    return buffer;
  }
  if (H5Tget_sign(file_type) == H5T_SGN_NONE) {
    std::uint64_t value = 0;
    check_status(H5Aread(attribute, H5T_NATIVE_UINT64, &value), where, "H5Aread");
    return std::to_string(value);
  }
  std::int64_t value = 0;
  check_status(H5Aread(attribute, H5T_NATIVE_INT64, &value), where, "H5Aread");
  return std::to_string(value);
}

struct ReadState {
  std::map<std::string, std::string>* values;
  const std::string* context;
  std::string error;
};

herr_t read_one(hid_t object, const char* name, const H5A_info_t*, void* client) {
  auto& state = *static_cast<ReadState*>(client);
  const std::string where = *state.context + " attribute '" + name + "'";
  try {
    Handle attribute = checked_attribute(H5Aopen(object, name, H5P_DEFAULT), where, "H5Aopen");
    Handle space = checked_dataspace(H5Aget_space(attribute.get()), where, "H5Aget_space");
    if (H5Sget_simple_extent_type(space.get()) != H5S_SCALAR) return 0;
    Handle type = checked_type(H5Aget_type(attribute.get()), where, "H5Aget_type");
    switch (H5Tget_class(type.get())) {
      case H5T_STRING: (*state.values)[name] = read_string_value(attribute.get(), type.get(), where); break;
      case H5T_INTEGER:
      case H5T_FLOAT: (*state.values)[name] = read_number_value(attribute.get(), type.get(), where); break;
      default: break;
    }
    return 0;
  } catch (const RecorderError& error) {
    state.error = error.what();
    return -1;
  }
}

}  // namespace

std::string truncate_utf8(const std::string& text, std::size_t max_bytes) {
  if (text.size() <= max_bytes) return text;
  std::size_t end = max_bytes;
  // Back up over continuation bytes (10xxxxxx) so the cut lands before a character's lead byte.
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0U) == 0x80U) --end;
  return text.substr(0, end);
}

void write_string_attribute(hid_t object, const std::string& name, const std::string& value,
                            const std::string& context) {
  Handle type = string_type(H5T_VARIABLE, context);
  const char* data = value.c_str();
  write_attribute(object, name, type.get(), &data, context);
}

void write_fixed_string_attribute(hid_t object, const std::string& name, const std::string& value,
                                  std::size_t size, const std::string& context) {
  Handle type = string_type(size, context);
  std::vector<char> buffer(size, '\0');
  const std::string fitted = truncate_utf8(value, size - 1);
  fitted.copy(buffer.data(), fitted.size());
  write_attribute(object, name, type.get(), buffer.data(), context);
}

void rewrite_fixed_string_attribute(hid_t object, const std::string& name, const std::string& value,
                                    const std::string& context) {
  const std::string where = context + " attribute '" + name + "'";
  Handle attribute = checked_attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT), where, "H5Aopen");
  Handle type = checked_type(H5Aget_type(attribute.get()), where, "H5Aget_type");
  const std::size_t size = H5Tget_size(type.get());
  std::vector<char> buffer(size, '\0');
  const std::string fitted = truncate_utf8(value, size - 1);
  fitted.copy(buffer.data(), fitted.size());
  check_status(H5Awrite(attribute.get(), type.get(), buffer.data()), where, "H5Awrite");
}

void write_int64_attribute(hid_t object, const std::string& name, std::int64_t value, const std::string& context) {
  write_attribute(object, name, H5T_NATIVE_INT64, &value, context);
}

void write_uint64_attribute(hid_t object, const std::string& name, std::uint64_t value,
                            const std::string& context) {
  write_attribute(object, name, H5T_NATIVE_UINT64, &value, context);
}

void write_double_attribute(hid_t object, const std::string& name, double value, const std::string& context) {
  write_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value, 0, context);
}

void write_array_attribute(hid_t object, const std::string& name, hid_t file_type, hid_t memory_type,
                           const void* values, std::size_t count, const std::string& context) {
  write_attribute(object, name, file_type, memory_type, values, count, context);
}

void read_array_attribute(hid_t object, const std::string& name, hid_t memory_type, void* values,
                          std::size_t count, const std::string& context) {
  const std::string where = context + " attribute '" + name + "'";
  const htri_t exists = H5Aexists(object, name.c_str());
  check_status(exists, where, "H5Aexists");
  if (exists == 0) throw RecorderError(context + ": no attribute '" + name + "'");
  Handle attribute = checked_attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT), where, "H5Aopen");
  Handle space = checked_dataspace(H5Aget_space(attribute.get()), where, "H5Aget_space");
  const hssize_t stored = H5Sget_simple_extent_npoints(space.get());
  if (stored != static_cast<hssize_t>(count))
    throw RecorderError(where + ": holds " + std::to_string(stored) + " values, not " +
                        std::to_string(count));
  Handle type = checked_type(H5Aget_type(attribute.get()), where, "H5Aget_type");
  if (const H5T_class_t kind = H5Tget_class(type.get()); kind != H5T_INTEGER && kind != H5T_FLOAT)
    throw RecorderError(where + ": not a number");
  check_status(H5Aread(attribute.get(), memory_type, values), where, "H5Aread");
}

void rewrite_uint64_attribute(hid_t object, const std::string& name, std::uint64_t value,
                              const std::string& context) {
  const std::string where = context + " attribute '" + name + "'";
  Handle attribute = checked_attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT), where, "H5Aopen");
  check_status(H5Awrite(attribute.get(), H5T_NATIVE_UINT64, &value), where, "H5Awrite");
}

std::map<std::string, std::string> read_attributes(hid_t object, const std::string& context) {
  std::map<std::string, std::string> values;
  ReadState state{&values, &context, {}};
  hsize_t position = 0;
  if (H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &position, read_one, &state) < 0) {
    if (!state.error.empty()) throw RecorderError(state.error);
    check_status(-1, context, "H5Aiterate2");
  }
  return values;
}

}  // namespace pressrig::record::h5
