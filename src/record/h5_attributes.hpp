// Private to pressrig_record and the DEM files (src/dem_scene): writing and reading the scalar attributes of
// the run files, and the short arrays (3-vectors) of a DEM state file.
//
// Lifecycle: stateless functions on an open HDF5 object (file, group or dataset). Threading: called by
// whichever single thread owns that object. Every function throws RecorderError naming `context` and the
// attribute.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <map>
#include <string>

namespace pressrig::record::h5 {

// Variable-length UTF-8 string: what h5py reads back as `str`.
void write_string_attribute(hid_t object, const std::string& name, const std::string& value,
                            const std::string& context);
// Fixed-length (`size` bytes, null-terminated) UTF-8 string: can be rewritten in place while the file is in
// SWMR write mode, where creating attributes is forbidden. `value` is cut at a character boundary to fit.
void write_fixed_string_attribute(hid_t object, const std::string& name, const std::string& value,
                                  std::size_t size, const std::string& context);
// Overwrites an existing fixed-length string attribute with `value` (cut to fit).
void rewrite_fixed_string_attribute(hid_t object, const std::string& name, const std::string& value,
                                    const std::string& context);
void write_int64_attribute(hid_t object, const std::string& name, std::int64_t value, const std::string& context);
void write_uint64_attribute(hid_t object, const std::string& name, std::uint64_t value,
                            const std::string& context);
void write_double_attribute(hid_t object, const std::string& name, double value, const std::string& context);
// A one-dimensional attribute of `count` values of `memory_type`, stored as `file_type` (h5py reads it back
// as an array).
void write_array_attribute(hid_t object, const std::string& name, hid_t file_type, hid_t memory_type,
                           const void* values, std::size_t count, const std::string& context);
// Overwrites an existing integer attribute (allowed in SWMR write mode, unlike creating one).
void rewrite_uint64_attribute(hid_t object, const std::string& name, std::uint64_t value,
                              const std::string& context);

// Reads the `count` values of a numeric attribute (a scalar when count is 1, else one-dimensional) into
// `values` as `memory_type`: the stored bits, not their decimal text. Throws when it is missing, holds
// another number of values or is not a number.
void read_array_attribute(hid_t object, const std::string& name, hid_t memory_type, void* values,
                          std::size_t count, const std::string& context);

// Every scalar attribute of `object` as text: strings as they are, integers and floats in decimal.
// Attributes of other shapes or classes are skipped.
std::map<std::string, std::string> read_attributes(hid_t object, const std::string& context);

// `text` cut to at most `max_bytes` bytes without splitting a UTF-8 character.
std::string truncate_utf8(const std::string& text, std::size_t max_bytes);

}  // namespace pressrig::record::h5
