// Two threads agree on every neighbour-list rebuild, even when one of them leaves a barrier late.
//
// ctest runs this with OMP_WAIT_POLICY=passive (tests/dem/CMakeLists.txt): every thread then sleeps at every
// barrier, and the one woken last arrives at the rebuild decision tens of microseconds after the other. Until
// 2026-12-21 the first thread could already be rebuilding the list by then; the late one read the new list,
// decided against a rebuild and the team hung (5 of 6 runs of compress_isotropic_1mpa.json on 2 threads
// within 30k steps, under that policy; 3 of 6 on a busy host without it).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <future>

#include "tests/dem/dem_test_scenes.hpp"
#include "tests/dem/expect_identical_grains.hpp"

namespace pressrig::dem {
namespace {

using namespace testing;

// A gas with a thin skin, so that a run crosses hundreds of rebuilds.
DemSystem fast_gas(int threads) {
  const Material glass;
  RandomPackingSpec spec;
  spec.n = 100;
  spec.volume_fraction = 0.3;
  spec.speed = 1.0;
  auto [grains, box] = random_packing(spec, glass);
  ContactParameters contact;
  contact.friction = 0.3;
  DemSettings settings;
  settings.time_step = 1e-8;
  settings.skin = 0.05 * spec.radius;
  settings.threads = threads;
  const ContactLaw law = law_for(glass, glass, contact);
  return DemSystem(std::move(grains), box, {}, law, law, GlobalDrag{}, settings);
}

// Short runs with the box changed between them, as a scene's box servo does: squeezed by 5 % over 100 runs,
// then let out again. The rebuilds are then mostly the box's doing: a rebuild resets the box change the
// decision measures, so a thread that read the list after another had rebuilt it decided otherwise. (With
// a fixed box the decision reads only the displacement, which a rebuild does not change.) A small system
// rebuilds in less time than a sleeping thread takes to wake.
void run_in_short_stretches(DemSystem& system, int stretches, std::atomic<int>* done = nullptr) {
  for (int r = 0; r < stretches; ++r) {
    if (done) done->store(r, std::memory_order_relaxed);
    system.run(7);
    const double factor = (r / 100) % 2 == 0 ? 1.0 - 5e-4 : 1.0 / (1.0 - 5e-4);
    Box changed = system.box();
    changed.hi = changed.lo + factor * changed.length();
    system.set_box(changed, true);
  }
}

TEST(RebuildAgreement, TwoThreadsCrossHundredsOfRebuildsWithoutHangingAndMatchOneThread) {
  constexpr int stretches = 4000;
  DemSystem two = fast_gas(2);
  std::atomic<int> done{0};
  auto finished = std::async(std::launch::async, [&] { run_in_short_stretches(two, stretches, &done); });
  // A hung team makes no progress at all; a busy host (ctest -j2 beside a CPU-bound test) only slows it.
  int seen = -1;
  while (finished.wait_for(std::chrono::seconds(30)) != std::future_status::ready) {
    const int now = done.load(std::memory_order_relaxed);
    if (now == seen) {
      // The team is stuck and cannot be joined: say so and leave, rather than let ctest's timeout guess.
      std::fprintf(
          stderr,
          "RebuildAgreement: 2 threads made no progress for 30 s, at run %d of %d: the team deadlocked at "
          "a neighbour-list rebuild\n",
          now, stretches);
      std::_Exit(1);
    }
    seen = now;
  }
  finished.get();
  ASSERT_GT(two.neighbours().rebuild_count(), 300u) << "the runs should cross many rebuilds";

  DemSystem one = fast_gas(1);
  run_in_short_stretches(one, stretches);
  ASSERT_EQ(one.neighbours().rebuild_count(), two.neighbours().rebuild_count());
  expect_identical_grains(one, two);
}

}  // namespace
}  // namespace pressrig::dem
