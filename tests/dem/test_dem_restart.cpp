// A system continued from its saved state (DemSystem::state, the restoring constructor) gives the bits of
// the run that never stopped: grains, every contact's history and sliding flag, the walls and their contacts,
// on any number of threads, across neighbour-list rebuilds and cell sorting. A damaged state is refused with
// what is wrong.
#include <gtest/gtest.h>

#include <limits>
#include <map>
#include <stdexcept>
#include <string>

#include "sim/dem/dem_state.hpp"
#include "sim/dem/measurements.hpp"
#include "tests/dem/dem_test_scenes.hpp"
#include "tests/dem/expect_identical_grains.hpp"

namespace pressrig::dem {
namespace {

using namespace testing;

void expect_identical_systems(const DemSystem& one, const DemSystem& other) {
  expect_identical_grains(one, other);
  if (::testing::Test::HasFatalFailure()) return;
  const auto& a = one.particles();
  const auto& b = other.particles();
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.id[i], b.id[i]) << "grain " << i;
    ASSERT_EQ(a.force[i], b.force[i]) << "grain " << i;
    ASSERT_EQ(a.image[i], b.image[i]) << "grain " << i;
  }
  const auto& ea = one.neighbours().entries;
  const auto& eb = other.neighbours().entries;
  ASSERT_EQ(ea.size(), eb.size());
  for (std::size_t k = 0; k < ea.size(); ++k) {
    ASSERT_EQ(ea[k].j, eb[k].j) << "entry " << k;
    ASSERT_EQ(ea[k].touching, eb[k].touching) << "entry " << k;
    ASSERT_EQ(ea[k].sliding, eb[k].sliding) << "entry " << k;
    ASSERT_EQ(ea[k].history.elastic_force, eb[k].history.elastic_force) << "entry " << k;
    ASSERT_EQ(one.neighbours().contact_force[k], other.neighbours().contact_force[k]) << "entry " << k;
  }
  ASSERT_EQ(one.walls().size(), other.walls().size());
  for (std::size_t w = 0; w < one.walls().size(); ++w) {
    EXPECT_EQ(one.walls()[w].point, other.walls()[w].point) << "wall " << w;
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(one.wall_contacts()[w].history[i].elastic_force,
                other.wall_contacts()[w].history[i].elastic_force)
          << "wall " << w << ", grain " << i;
      ASSERT_EQ(one.wall_contacts()[w].work[i], other.wall_contacts()[w].work[i]) << "wall " << w;
    }
  }
  EXPECT_EQ(one.time(), other.time());
  EXPECT_EQ(one.step_count(), other.step_count());
  EXPECT_EQ(stress(one).contact, stress(other).contact);
}

std::size_t sliding_contacts(const DemSystem& system) {
  std::size_t sliding = 0;
  system.for_each_contact([&](const ContactView& c) { sliding += c.sliding; });
  return sliding;
}

TEST(Restart, AContinuedSystemGivesTheBitsOfTheRunThatNeverStopped) {
  const PlateScene scene;
  DemSystem through = scene.build(2);
  through.run(600);
  through.run(600);

  DemSystem first_half = scene.build(2);
  first_half.run(600);
  ASSERT_GT(sliding_contacts(first_half), 0u) << "the state should hold sliding contacts";
  ASSERT_GT(wall_work(first_half), 0.0) << "and the plate should have pushed";
  DemSystem continued = scene.restore(first_half.state(), 2);
  expect_identical_systems(first_half, continued);  // before any step, as measurements see it
  continued.run(600);
  EXPECT_GT(continued.neighbours().rebuild_count(), 0u) << "the continuation should cross a rebuild";
  expect_identical_systems(through, continued);
}

// Forces are bitwise the same on any thread count, so a state saved on two threads continues on one.
TEST(Restart, AStateSavedOnTwoThreadsContinuesOnOneWithTheSameBits) {
  const PlateScene scene;
  DemSystem through = scene.build(1);
  through.run(500);
  through.run(500);
  DemSystem first_half = scene.build(2);
  first_half.run(500);
  DemSystem continued = scene.restore(first_half.state(), 1);
  continued.run(500);
  expect_identical_systems(through, continued);
}

// What the state is there for: the same grains without their contacts' history do not continue the run.
TEST(Restart, GrainsWithoutTheirContactHistoryDoNotContinueTheRun) {
  const PlateScene scene;
  DemSystem through = scene.build(1);
  through.run(500);
  through.run(500);
  DemSystem first_half = scene.build(1);
  first_half.run(500);
  DemState forgetful = first_half.state();
  std::size_t springs = 0;
  for (auto& e : forgetful.neighbours.entries)
    if (e.touching) {
      e.history = TangentialHistory{};
      ++springs;
    }
  ASSERT_GT(springs, 10u);
  DemSystem continued = scene.restore(std::move(forgetful), 1);
  continued.run(500);
  double largest_difference = 0.0;
  for (std::size_t i = 0; i < through.particles().size(); ++i)
    largest_difference = std::max(
        largest_difference, (through.particles().velocity[i] - continued.particles().velocity[i]).norm());
  EXPECT_GT(largest_difference, 1e-6) << "m/s: the Mindlin springs carry the tangential forces";
}

// A continued scene may use another skin: the saved list keeps its own until its next rebuild, which takes
// the new one; the physics is the same, only the rebuilds (and the wrapping into the box) come at other
// steps.
TEST(Restart, AnotherSkinTakesEffectAtTheNextRebuild) {
  const PlateScene scene;
  DemSystem through = scene.build(1);
  through.run(500);
  through.run(1500);
  DemSystem first_half = scene.build(1);
  first_half.run(500);
  DemSystem continued = scene.restore(first_half.state(), 1, 1.5 * scene.settings.skin);
  EXPECT_EQ(continued.neighbours().skin(), scene.settings.skin);
  continued.run(1500);
  ASSERT_GT(continued.neighbours().rebuild_count(), 0u);
  EXPECT_EQ(continued.neighbours().skin(), 1.5 * scene.settings.skin);
  // the cells are another size, so cell sorting puts the grains in another order: match them by id
  std::map<std::int64_t, std::size_t> index_of;
  for (std::size_t i = 0; i < continued.particles().size(); ++i) index_of[continued.particles().id[i]] = i;
  const Vec3 length = through.box().length();
  for (std::size_t i = 0; i < through.particles().size(); ++i) {
    const std::size_t c = index_of.at(through.particles().id[i]);
    const Vec3 apart = through.particles().unwrapped(i, length) - continued.particles().unwrapped(c, length);
    ASSERT_LT(apart.norm(), 1e-12) << "m, grain " << through.particles().id[i];
  }
}

void expect_refused(DemState state, const std::string& words) {
  const PlateScene scene;
  try {
    scene.restore(std::move(state), 1);
    ADD_FAILURE() << "a state that " << words << " was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(Restart, ADamagedStateIsRefusedWithWhatIsWrong) {
  const PlateScene scene;
  DemSystem system = scene.build(1);
  system.run(200);
  const DemState good = system.state();
  ASSERT_NO_THROW(scene.restore(good, 1));
  {
    DemState s = good;
    s.neighbours.entries[3].j = static_cast<std::int32_t>(s.particles.size());
    expect_refused(std::move(s), "not one after its row's");
  }
  {
    DemState s = good;
    s.neighbours.offsets.pop_back();
    expect_refused(std::move(s), "row offsets for 300 grains");
  }
  {
    DemState s = good;
    s.neighbours.entries[0].shift_code = 27;
    expect_refused(std::move(s), "image code 27");
  }
  {
    DemState s = good;
    s.particles.velocity.pop_back();
    expect_refused(std::move(s), "grain arrays of different lengths");
  }
  {
    DemState s = good;
    s.particles.force[5].x() = std::numeric_limits<double>::quiet_NaN();
    expect_refused(std::move(s), "is not finite");
  }
  {
    DemState s = good;
    s.wall_contacts.pop_back();
    expect_refused(std::move(s), "contact state for 1 walls and 2 walls");
  }
  {
    DemState s = good;
    s.wall_contacts[1].sliding[0] = 1;
    s.wall_contacts[1].touching[0] = 0;
    expect_refused(std::move(s), "wall plate");
  }
}

}  // namespace
}  // namespace pressrig::dem
