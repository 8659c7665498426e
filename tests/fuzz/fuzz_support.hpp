// What the fuzz targets share: a check that ends the process where a fuzzer (or the corpus replay under
// ctest) sees it. Each target's LLVMFuzzerTestOneInput is called on one thread, once per input.
#pragma once

#include <cstdio>
#include <cstdlib>

namespace pressrig::fuzz {

// An invariant of the code under test failed for this input: say which, and abort so that libFuzzer saves
// the input and the replay fails.
inline void require(bool holds, const char* invariant) {
  if (!holds) {
    std::fprintf(stderr, "fuzz invariant broken: %s\n", invariant);
    std::abort();
  }
}

}  // namespace pressrig::fuzz
