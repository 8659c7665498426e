#include "record/global_heap_check.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "record/superblock.hpp"

namespace pressrig::record {

namespace {

// HDF5 file format specification, "Global Heap": a collection is the signature "GCOL", version 1, 3 reserved
// bytes and its size (8 bytes in our files: the superblock's size of lengths), then objects, each an index (2
// bytes), a reference count (2), 4 reserved bytes and its size (8), then its data padded to 8 bytes. Object 0
// is the free space, its size counting its own header; a tail shorter than a header is free space too.
constexpr std::size_t collection_header_bytes = 16;
constexpr std::size_t object_header_bytes = 16;
constexpr std::uint64_t smallest_collection = 4096;  // H5HG_MINSIZE

std::uint64_t little_endian(const unsigned char* bytes, int count) {
  std::uint64_t value = 0;
  for (int i = count - 1; i >= 0; --i) value = (value << 8) | bytes[i];
  return value;
}

std::string at(std::size_t offset) {
  return "at byte " + std::to_string(offset);
}

// The problem with the collection whose signature is at `start`, or empty. A "GCOL" that is not followed by
// version 1 and zero reserved bytes is taken for sample data that happens to spell it, not a collection.
std::string collection_problem(int fd, std::uint64_t file_size, std::uint64_t start) {
  unsigned char header[collection_header_bytes];
  if (start + collection_header_bytes > file_size ||
      ::pread(fd, header, sizeof header, static_cast<off_t>(start)) != static_cast<ssize_t>(sizeof header))
    return {};
  if (header[4] != 1 || header[5] != 0 || header[6] != 0 || header[7] != 0) return {};
  const std::uint64_t size = little_endian(header + 8, 8);
  const std::string collection = "a collection of " + std::to_string(size) + " bytes " + at(start);
  if (size < smallest_collection || size > file_size - start)
    return "a global heap collection " + at(start) + " claims " + std::to_string(size) +
           " bytes (the file has " + std::to_string(file_size - start) +
           " from there, and a collection is at least 4096)";
  const std::uint64_t end = start + size;
  std::uint64_t object = start + collection_header_bytes;
  while (end - object >= object_header_bytes) {
    unsigned char object_header[object_header_bytes];
    if (::pread(fd, object_header, sizeof object_header, static_cast<off_t>(object)) !=
        static_cast<ssize_t>(sizeof object_header))
      return {};  // unreadable: HDF5 will say so
    const std::uint64_t index = little_endian(object_header, 2);
    const std::uint64_t data_bytes = little_endian(object_header + 8, 8);
    const std::uint64_t room = end - object;
    const bool fits = index == 0 ? data_bytes >= object_header_bytes && data_bytes <= room
                                 : data_bytes <= room - object_header_bytes;
    if (!fits)
      return "a global heap object " + at(object) + " claims " + std::to_string(data_bytes) + " bytes in " +
             collection;
    const std::uint64_t padded = (data_bytes + 7) / 8 * 8;
    const std::uint64_t taken = index == 0 ? data_bytes : object_header_bytes + padded;
    if (taken > room) return "a global heap object " + at(object) + " runs past the end of " + collection;
    object += taken;
  }
  return {};
}

}  // namespace

std::string global_heap_problem(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return {};
  struct stat status {};
  if (::fstat(fd, &status) != 0 || !S_ISREG(status.st_mode)) {
    ::close(fd);
    return {};
  }
  const auto file_size = static_cast<std::uint64_t>(status.st_size);
  // The layout read below has 8-byte lengths: our files, and most.
  if (superblock_size_of_lengths(path) != 8) {
    ::close(fd);
    return {};
  }
  // Read in blocks (faster here than mapping the file), each starting with the last 3 bytes of the one
  // before, so that a signature across a block boundary is found; memchr for the first letter, then the rest.
  constexpr std::size_t block = 4 << 20;
  constexpr std::size_t carry = 3;
  std::vector<unsigned char> buffer(block + carry);
  std::size_t kept = 0;        // bytes carried over at the buffer's start
  std::uint64_t consumed = 0;  // file offset of buffer[kept]
  std::string problem;
  for (;;) {
    const ssize_t got = ::read(fd, buffer.data() + kept, block);
    if (got <= 0) break;
    const std::size_t filled = kept + static_cast<std::size_t>(got);
    const std::uint64_t base = consumed - kept;  // file offset of buffer[0]
    for (const unsigned char* at_g = buffer.data(); problem.empty();) {
      const std::size_t left = buffer.data() + filled - at_g;
      if (left < 4) break;
      at_g = static_cast<const unsigned char*>(std::memchr(at_g, 'G', left - 3));
      if (at_g == nullptr) break;
      if (std::memcmp(at_g + 1, "COL", 3) == 0)
        problem = collection_problem(fd, file_size, base + static_cast<std::uint64_t>(at_g - buffer.data()));
      ++at_g;
    }
    if (!problem.empty()) break;
    consumed += static_cast<std::uint64_t>(got);
    kept = std::min(carry, filled);
    std::memmove(buffer.data(), buffer.data() + filled - kept, kept);
  }
  ::close(fd);
  return problem;
}

}  // namespace pressrig::record
