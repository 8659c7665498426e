// Private to pressrig_record: a check of a file's HDF5 global heap collections, made before HDF5 reads them.
// Variable-length strings (most attributes of both run files) live in these collections, which carry no
// checksum; HDF5 1.10 trusts each object's stored size and copies that many bytes, so one damaged size field
// crashes the reader (a segmentation fault in H5HG_read) where every other damage gives an error. Stateless;
// any thread. It reads the whole file (0.04 s for 180 MB in the page cache).
#pragma once

#include <string>

namespace pressrig::record {

// Empty when every global heap collection in the file is well formed (each object's size fits inside its
// collection, and no object runs past its end), when the file is not an HDF5 file with 8-byte lengths, or
// cannot be read (HDF5 then says why); otherwise
// what is wrong and where ("a global heap object at byte 2064 claims 2046820360 bytes in a collection of
// 4096 at byte 2048").
std::string global_heap_problem(const std::string& path);

}  // namespace pressrig::record
