// Tangential history survives neighbour-list rebuilds and periodic wraps.
#include <gtest/gtest.h>

#include <limits>

#include "sim/dem/measurements.hpp"
#include "tests/dem/dem_test_scenes.hpp"

namespace pressrig::dem {
namespace {

using namespace testing;

constexpr double kRadius = 1e-4;

// Two grains stacked in z, pressed together (overlap 1e-6 m) and driven kinematically (velocities reset before
// every step, no spin) past each other in x at 0.3 and 0.1 m/s, so the contact is sheared at 0.2 m/s: it loads
// its Mindlin spring and then slides (mu = 0.5). Fully periodic box; `centre` places the pair.
DemSystem sheared_pair(const Vec3& centre, double box_length, double skin, bool sort = false) {
  const Material glass;
  ParticleSystem grains;
  const double half_gap = kRadius - 0.5e-6;
  grains.add(centre + Vec3(0, 0, -half_gap), kRadius, glass.density);
  grains.add(centre + Vec3(0, 0, half_gap), kRadius, glass.density);
  Box box;
  box.hi = Vec3::Constant(box_length);
  ContactParameters p;
  p.friction = 0.5;
  DemSettings s;
  s.time_step = 1e-9;
  s.skin = skin;
  s.sort_grains = sort;
  const ContactLaw law = make_contact_law(glass, glass, p, "sheared pair");
  return DemSystem(std::move(grains), box, {}, law, law, GlobalDrag{}, s);
}

void drive(DemSystem& system, int steps, bool upper_faster = false) {
  for (int s = 0; s < steps; ++s) {
    ParticleSystem& g = system.mutable_particles();
    // grains are identified by id (1: lower, 2: upper): sorting may swap their indices
    const std::size_t lower = g.id[0] == 1 ? 0 : 1;
    g.velocity[lower] = Vec3(upper_faster ? 0.1 : 0.3, 0, 0);
    g.velocity[1 - lower] = Vec3(upper_faster ? 0.3 : 0.1, 0, 0);
    g.angular_velocity[0].setZero();
    g.angular_velocity[1].setZero();
    system.step();
  }
}

// A grain within half an ulp below the box's lo is shifted by L onto hi, which is lo's image: it is put at
// lo, and its image count must say it has not crossed, or its unwrapped position is off by a whole box.
TEST(History, AGrainJustBelowTheBoxIsWrappedOntoLoWithoutACrossing) {
  DemSystem system = sheared_pair(Vec3::Constant(5e-4), 1e-3, 2e-5);
  ParticleSystem& g = system.mutable_particles();
  g.position[0].x() = std::nextafter(0.0, -1.0);  // lo - 5e-324
  system.refresh();                               // rebuilds the list, wrapping the grain into the box
  const Vec3 length = system.box().length();
  EXPECT_EQ(system.particles().position[0].x(), 0.0);
  EXPECT_EQ(system.particles().image[0][0], 0);
  EXPECT_NEAR(system.particles().unwrapped(0, length).x(), 0.0, 1e-15);
}

// set_box keeps the rule the constructor checks: an axis too short for a grain's two images is refused.
TEST(History, ABoxTooShortForItsGrainsIsRefusedBySetBox) {
  DemSystem system = sheared_pair(Vec3::Constant(5e-4), 1e-3, 2e-5);
  Box shorter = system.box();
  shorter.hi.x() = 1.5 * (2.0 * kRadius + 2e-5);  // below 2 (2 r + skin)
  try {
    system.set_box(shorter, false);
    FAIL() << "accepted a periodic axis of " << shorter.hi.x() << " m";
  } catch (const std::invalid_argument& refused) {
    EXPECT_NE(std::string(refused.what()).find("periodic axis 0"), std::string::npos) << refused.what();
  }
  EXPECT_EQ(system.box().hi.x(), 1e-3);  // kept
}

struct ContactSnapshot {
  Vec3 force = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  bool sliding = false;
  int count = 0;
};

// The contact as seen from the lower grain (id 1).
ContactSnapshot contact_of(const DemSystem& s) {
  ContactSnapshot snap;
  s.for_each_contact([&](const ContactView& c) {
    if (c.j < 0) return;  // walls
    const double sign = s.particles().id[c.i] == 1 ? 1.0 : -1.0;
    snap.force = sign * c.force_on_i;
    snap.normal = sign * c.normal;
    snap.sliding = c.sliding;
    ++snap.count;
  });
  return snap;
}

TEST(History, SurvivesNeighbourListRebuilds) {
  const double length = 20 * kRadius;
  DemSystem reference = sheared_pair(Vec3::Constant(length / 2), length, 0.5 * kRadius);
  DemSystem rebuilt = sheared_pair(Vec3::Constant(length / 2), length, 0.5 * kRadius);
  rebuilt.force_rebuild_every_step(true);
  for (int block = 0; block < 10; ++block) {
    drive(reference, 50);
    drive(rebuilt, 50);
    const ContactSnapshot a = contact_of(reference), b = contact_of(rebuilt);
    ASSERT_EQ(a.count, 1);
    ASSERT_EQ(b.count, 1);
    EXPECT_EQ(a.force, b.force) << "after " << reference.step_count() << " steps";
    EXPECT_EQ(a.sliding, b.sliding);
  }
  EXPECT_GT(rebuilt.neighbours().rebuild_count(), 500u);
  EXPECT_LT(reference.neighbours().rebuild_count(), 5u);
  // and the spring did load: the tangential force is far beyond one step's increment
  const ContactSnapshot last = contact_of(rebuilt);
  const Vec3 tangential = last.force - last.force.z() * Vec3::UnitZ();
  EXPECT_GT(tangential.norm(), 0.05 * std::abs(last.force.z()));
}

// A grain blown a billion box lengths away between two stability checks is left where it is at a rebuild, for
// the next check to name: wrapped, its image count overflowed (undefined behaviour, seen by UBSan in a
// damping blow-up) and its position went to wherever the garbage put it.
TEST(History, AGrainBlownFarOutOfThePeriodicBoxIsNotWrappedAtARebuild) {
  const double length = 20 * kRadius;
  DemSystem system = sheared_pair(Vec3::Constant(length / 2), length, 0.5 * kRadius);
  system.force_rebuild_every_step(true);
  ParticleSystem& grains = system.mutable_particles();
  grains.position[0].x() = 1e300;
  grains.position[1].y() = std::nan("");
  system.step();
  EXPECT_EQ(system.particles().position[0].x(), 1e300);
  EXPECT_EQ(system.particles().image[0][0], 0);
  EXPECT_EQ(system.particles().image[1][1], 0);
}

TEST(History, APairInABoxAKilometreWideLoadsItsSpringAsInASmallBox) {
  // 1 km is 4e6 cells of 2 r + skin on each axis, 6e19 in all: the grid is capped near the grain count (and
  // each axis clamped before its int cast), so the list is built from a handful of cells.
  const double small = 20 * kRadius, huge = 1000.0;
  DemSystem reference = sheared_pair(Vec3::Constant(small / 2), small, 0.5 * kRadius);
  DemSystem wide = sheared_pair(Vec3::Constant(huge / 2), huge, 0.5 * kRadius);
  wide.force_rebuild_every_step(true);
  drive(reference, 300);
  drive(wide, 300);
  const ContactSnapshot a = contact_of(reference), b = contact_of(wide);
  ASSERT_EQ(b.count, 1);
  EXPECT_EQ(wide.neighbours().size(), 1u);
  // At 500 m a position carries 1e-13 m of round-off, a millionth of the 1e-6 m overlap.
  EXPECT_LT((a.force - b.force).norm(), 1e-5 * a.force.norm())
      << a.force.transpose() << " | " << b.force.transpose();
  EXPECT_EQ(a.sliding, b.sliding);
}

TEST(History, SurvivesPeriodicWrapsAndReachesTheCoulombLimit) {
  const double length = 20 * kRadius;
  // one pair in the middle, one next to the periodic x boundary, which its lower grain crosses first
  DemSystem middle = sheared_pair(Vec3::Constant(length / 2), length, 0.005 * kRadius);
  DemSystem edge = sheared_pair(Vec3(length - 0.2e-6, length / 2, length / 2), length, 0.005 * kRadius);
  bool straddled = false;
  for (int block = 0; block < 40; ++block) {
    drive(middle, 100);
    drive(edge, 100);
    const ContactSnapshot a = contact_of(middle), b = contact_of(edge);
    ASSERT_EQ(b.count, 1) << "the contact across the boundary must not be lost";
    EXPECT_LT((a.force - b.force).norm(), 1e-9 * a.force.norm()) << "after " << edge.step_count() << " steps";
    EXPECT_EQ(a.sliding, b.sliding);
    const auto& im = edge.particles().image;
    straddled = straddled || im[0][0] != im[1][0];
  }
  EXPECT_TRUE(straddled) << "the contact must have spanned the boundary (one grain wrapped, not the other)";
  EXPECT_EQ(edge.particles().image[1][0], 1) << "both grains end across the x boundary";
  const ContactSnapshot last = contact_of(edge);
  EXPECT_TRUE(last.sliding);
  const double normal_force = last.force.dot(last.normal);
  const Vec3 tangential = last.force - normal_force * last.normal;
  EXPECT_NEAR(tangential.norm(), 0.5 * normal_force, 1e-9 * normal_force);
}

TEST(History, SurvivesReorderingOfGrainsAcrossTheBoundary) {
  // With sort_grains the grain that wraps moves to the other end of the cell order, so the pair's row and
  // orientation in the half list flip: history must follow, with its sign.
  const double length = 20 * kRadius;
  DemSystem middle = sheared_pair(Vec3::Constant(length / 2), length, 0.005 * kRadius);
  DemSystem sorted = sheared_pair(Vec3(length - 0.2e-6, length / 2, length / 2), length, 0.005 * kRadius, true);
  bool flipped = false;
  for (int block = 0; block < 40; ++block) {
    drive(middle, 100, true);  // the upper grain (second in cell order) wraps first
    drive(sorted, 100, true);
    const ContactSnapshot a = contact_of(middle), b = contact_of(sorted);
    ASSERT_EQ(b.count, 1);
    EXPECT_LT((a.force - b.force).norm(), 1e-9 * a.force.norm()) << "after " << sorted.step_count() << " steps";
    flipped = flipped || sorted.particles().id[0] != 1;
  }
  EXPECT_TRUE(flipped) << "the reordering should have swapped the two grains";
}

}  // namespace
}  // namespace pressrig::dem
