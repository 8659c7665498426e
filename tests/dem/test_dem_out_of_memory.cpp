// A machine short of memory, in the middle of a run: a neighbour-list rebuild or a change of the thread
// borders that cannot allocate must reach run()'s caller as std::bad_alloc, which `pressrig dem` reports
// with the step and keeps the file's rows for, and not end the process from inside the OpenMP region
// (std::terminate, the run file left unfinished).
//
// This executable replaces the global operator new (for itself only) so that a test can refuse every
// allocation from a size up, as an exhausted machine would refuse a large list.
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <limits>
#include <new>

#include "tests/dem/dem_test_scenes.hpp"

namespace {
std::atomic<std::size_t> refuse_from_bytes{std::numeric_limits<std::size_t>::max()};
}  // namespace

void* operator new(std::size_t size) {
  if (size >= refuse_from_bytes.load(std::memory_order_relaxed)) throw std::bad_alloc();
  if (void* block = std::malloc(size == 0 ? 1 : size)) return block;
  throw std::bad_alloc();
}
// The replacement new above takes its blocks from malloc, so free is the matching release; GCC 12, seeing
// free in an operator delete, warns of a mismatch (-Wmismatched-new-delete) that is not one.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* block) noexcept { std::free(block); }
void operator delete(void* block, std::size_t) noexcept { std::free(block); }
#pragma GCC diagnostic pop

namespace pressrig::dem {
namespace {

using namespace testing;

// Refuses every allocation of at least `bytes` while it lives.
struct RefusedAllocations {
  explicit RefusedAllocations(std::size_t bytes) { refuse_from_bytes = bytes; }
  ~RefusedAllocations() { refuse_from_bytes = std::numeric_limits<std::size_t>::max(); }
};

DemSystem gas(int threads) {
  const Material glass;
  RandomPackingSpec spec;
  spec.n = 400;
  auto [grains, box] = random_packing(spec, glass);
  DemSettings s;
  s.time_step = 5e-9;
  s.skin = 0.2 * spec.radius;
  s.threads = threads;
  const ContactLaw law = make_contact_law(glass, glass, ContactParameters{}, "out-of-memory gas");
  return DemSystem(std::move(grains), box, {}, law, law, GlobalDrag{}, s);
}

TEST(OutOfMemory, ARebuildThatCannotAllocateReachesTheCaller) {
  for (int threads : {1, 2}) {
    DemSystem system = gas(threads);
    system.run(20);  // the borders of `threads` chunks are built: the next allocations are the rebuild's
    const std::size_t rebuilds = system.neighbours().rebuild_count();
    system.force_rebuild_every_step(true);
    {
      RefusedAllocations refused(16 * 1024);  // the list's entries take 400 x 4 x 32 B and more
      EXPECT_THROW(system.run(10), std::bad_alloc) << threads << " thread(s)";
    }
    EXPECT_EQ(system.neighbours().rebuild_count(), rebuilds) << "the rebuild did not complete";
    EXPECT_EQ(system.step_count(), 20u) << "a failed run does not count its steps";
  }
}

TEST(OutOfMemory, NewThreadBordersThatCannotAllocateReachTheCaller) {
  DemSystem system = gas(1);
  system.run(20);
  system.set_threads(2);  // the next run splits the grains into two chunks, with their border lists
  {
    RefusedAllocations refused(4 * 1024);
    EXPECT_THROW(system.run(10), std::bad_alloc);
  }
  EXPECT_EQ(system.step_count(), 20u);
}

TEST(OutOfMemory, TheSameRunWithMemoryCompletes) {
  // The control: without the refusal, the runs above complete (so their throws were the refusal's).
  DemSystem system = gas(2);
  system.run(20);
  system.force_rebuild_every_step(true);
  system.run(10);
  EXPECT_EQ(system.step_count(), 30u);
  EXPECT_GE(system.neighbours().rebuild_count(), 10u);
}

}  // namespace
}  // namespace pressrig::dem
