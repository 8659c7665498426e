// Measurements on hand-built configurations whose answers are known in closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sim/dem/measurements.hpp"
#include "tests/dem/dem_test_scenes.hpp"

namespace pressrig::dem {
namespace {

using namespace testing;

constexpr double kRadius = 1e-4;

DemSystem make(ParticleSystem grains, const Box& box, double friction = 0.3) {
  const Material glass;
  ContactParameters p;
  p.friction = friction;
  const ContactLaw law = make_contact_law(glass, glass, p, "measurement test");
  DemSettings s;
  s.time_step = 1e-9;
  s.skin = 0.1 * kRadius;
  return DemSystem(std::move(grains), box, {}, law, law, GlobalDrag{}, s);
}

Box cube(double length) {
  Box b;
  b.hi = Vec3::Constant(length);
  return b;
}

TEST(Measurements, PairStressIsBranchTimesForceOverVolume) {
  const Material glass;
  ParticleSystem g;
  const double d = 2e-6;
  g.add(Vec3(5e-4, 5e-4, 5e-4), kRadius, glass.density);
  g.add(Vec3(5e-4 + 2 * kRadius - d, 5e-4, 5e-4), kRadius, glass.density, Vec3(1.0, 0, 0));
  const double length = 1e-3;
  DemSystem s = make(std::move(g), cube(length));
  const double fn = 4.0 / 3.0 * pair_moduli(glass, glass).e_star * std::sqrt(kRadius / 2) * std::pow(d, 1.5);
  const Stress st = stress(s);
  const double volume = length * length * length;
  EXPECT_NEAR(st.contact(0, 0), (2 * kRadius - d) * fn / volume, 1e-9 * st.contact(0, 0));
  EXPECT_NEAR(st.contact(1, 1), 0.0, 1e-12 * st.contact(0, 0));
  EXPECT_NEAR(st.contact_pressure(), st.contact(0, 0) / 3, 1e-12 * st.contact(0, 0));
  EXPECT_NEAR(st.kinetic(0, 0), s.particles().mass[1] * 1.0 / volume, 1e-12 * st.kinetic(0, 0));
  const KineticEnergy ke = kinetic_energy(s.particles());
  EXPECT_NEAR(ke.translational, 0.5 * s.particles().mass[1], 1e-15);
  EXPECT_EQ(ke.rotational, 0.0);
  EXPECT_NEAR(contact_elastic_energy(s), 0.4 * fn * d, 1e-9 * fn * d);
}

TEST(Measurements, PeriodicImageContactsCountInTheVirial) {
  const Material glass;
  ParticleSystem a, b;
  const double length = 1e-3, d = 2e-6;
  // the same pair, once inside the box and once across the x boundary
  a.add(Vec3(4e-4, 5e-4, 5e-4), kRadius, glass.density);
  a.add(Vec3(4e-4 + 2 * kRadius - d, 5e-4, 5e-4), kRadius, glass.density);
  b.add(Vec3(length - kRadius + d / 2 + 1e-9, 5e-4, 5e-4), kRadius, glass.density);
  b.add(Vec3(kRadius - d / 2 + 1e-9, 5e-4, 5e-4), kRadius, glass.density);
  const Stress sa = stress(make(std::move(a), cube(length)));
  const Stress sb = stress(make(std::move(b), cube(length)));
  EXPECT_GT(sa.contact_pressure(), 0.0);
  EXPECT_NEAR(sb.contact_pressure() / sa.contact_pressure(), 1.0, 1e-6);
}

// stress() sums the grain pairs straight from the neighbour list, for speed: it must give, bit for bit, the
// sum over every contact for_each_contact visits (grain pairs, then walls), on a dense packing with walls.
TEST(Measurements, StressIsTheContactVirialBitForBit) {
  const Material glass;
  ContactParameters parameters;
  parameters.friction = 0.3;
  parameters.eta_n0 = 1e11;
  const ContactLaw law = make_contact_law(glass, glass, parameters, "virial test");
  RandomPackingSpec spec;
  spec.n = 400;
  spec.volume_fraction = 0.3;
  auto [grains, box] = random_packing(spec, glass);
  box.periodic = {true, true, false};  // walls at both z ends, pressed into the grains
  const double length = box.hi.z();
  std::vector<Wall> walls(2);
  walls[0].point = Vec3(0, 0, 0.3 * spec.radius);
  walls[0].normal = Vec3::UnitZ();
  walls[1].point = Vec3(0, 0, length - 0.3 * spec.radius);
  walls[1].normal = -Vec3::UnitZ();
  DemSettings settings;
  settings.time_step = 1e-9;
  settings.skin = 0.2 * spec.radius;
  DemSystem system(std::move(grains), box, walls, law, law, GlobalDrag{}, settings);
  system.run(400);  // contacts form and slide; the last step records their forces

  Mat3 contact = Mat3::Zero(), kinetic = Mat3::Zero();
  std::size_t pairs = 0, wall_contacts = 0;
  system.for_each_contact([&](const ContactView& c) {
    contact += c.branch * c.force_on_i.transpose();
    ++(c.j >= 0 ? pairs : wall_contacts);
  });
  const auto& p = system.particles();
  for (std::size_t i = 0; i < p.size(); ++i) kinetic += p.mass[i] * p.velocity[i] * p.velocity[i].transpose();
  ASSERT_GT(pairs, 20u);
  ASSERT_GT(wall_contacts, 0u);
  const Stress measured = stress(system);
  const double volume = system.box().volume();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      EXPECT_EQ(measured.contact(a, b), contact(a, b) / volume) << a << b;
      EXPECT_EQ(measured.kinetic(a, b), kinetic(a, b) / volume) << a << b;
    }
}

TEST(Measurements, CoordinationWithAndWithoutRattlers) {
  // A compressed tetrahedron (every grain has 3 contacts) plus one free grain.
  const Material glass;
  ParticleSystem g;
  const double s = 2 * kRadius * 0.999;  // centre distance: overlapping
  const Vec3 base(3e-4, 3e-4, 3e-4);
  g.add(base, kRadius, glass.density);
  g.add(base + Vec3(s, 0, 0), kRadius, glass.density);
  g.add(base + Vec3(s / 2, s * std::sqrt(3.0) / 2, 0), kRadius, glass.density);
  g.add(base + Vec3(s / 2, s * std::sqrt(3.0) / 6, s * std::sqrt(2.0 / 3.0)), kRadius, glass.density);
  g.add(Vec3(1.5e-3, 1.5e-3, 1.5e-3), kRadius, glass.density);  // free
  const DemSystem sys = make(std::move(g), cube(2e-3));
  const ContactStatistics st = contact_statistics(sys, 4);
  EXPECT_EQ(st.grain_contacts, 6u);
  EXPECT_NEAR(st.coordination, 12.0 / 5.0, 1e-12);
  EXPECT_EQ(st.rattlers, 5u);  // with min 4 contacts nobody carries load
  EXPECT_EQ(st.coordination_without_rattlers, 0.0);
  const ContactStatistics three = contact_statistics(sys, 3);
  EXPECT_EQ(three.rattlers, 1u);  // only the free grain
  EXPECT_NEAR(three.coordination_without_rattlers, 3.0, 1e-12);
}

// Rattlers are removed until none is left: a pendant chain off a tetrahedron, P2 - P1 - T0, loses P2 (one
// contact) and then P1, which P2's removal leaves with one. Without the iteration P1 would stay, and Z
// without rattlers would be (6 + 1) 2 / 5 = 2.8 instead of the tetrahedron's 3.
TEST(Measurements, RattlersAreRemovedUntilNoneIsLeft) {
  const Material glass;
  ParticleSystem g;
  const double s = 2 * kRadius * 0.999;
  const Vec3 base(8e-4, 8e-4, 8e-4);
  g.add(base, kRadius, glass.density);  // T0
  g.add(base + Vec3(s, 0, 0), kRadius, glass.density);
  g.add(base + Vec3(s / 2, s * std::sqrt(3.0) / 2, 0), kRadius, glass.density);
  g.add(base + Vec3(s / 2, s * std::sqrt(3.0) / 6, s * std::sqrt(2.0 / 3.0)), kRadius, glass.density);
  g.add(base - Vec3(s, 0, 0), kRadius, glass.density);      // P1, on T0 only
  g.add(base - Vec3(2 * s, 0, 0), kRadius, glass.density);  // P2, on P1 only
  const DemSystem sys = make(std::move(g), cube(2e-3));
  const ContactStatistics st = contact_statistics(sys, 2);
  EXPECT_EQ(st.grain_contacts, 8u);
  EXPECT_EQ(st.rattlers, 2u);
  EXPECT_NEAR(st.coordination_without_rattlers, 3.0, 1e-12);
}

// A wall contact's share of the stress in closed form: one grain at rest on a floor, its centre h = r - d
// above it, adds h F_n / V to sigma_zz (F_n Hertz's on a flat, R* = r).
TEST(Measurements, AWallContactsStressIsItsBranchTimesItsForceOverTheVolume) {
  const Material glass;
  ParticleSystem g;
  const double overlap = 1e-6, h = kRadius - overlap;
  g.add(Vec3(5e-4, 5e-4, h), kRadius, glass.density);
  Box box = cube(1e-3);
  box.periodic = {true, true, false};
  std::vector<Wall> walls(1);
  walls[0].point = Vec3::Zero();
  walls[0].normal = Vec3::UnitZ();
  ContactParameters p;
  const ContactLaw law = make_contact_law(glass, glass, p, "wall virial test");
  DemSettings settings;
  settings.time_step = 1e-9;
  settings.skin = 0.1 * kRadius;
  const DemSystem sys(std::move(g), box, walls, law, law, GlobalDrag{}, settings);
  const double e_star = glass.youngs_modulus() / (2.0 * (1.0 - glass.poisson_ratio * glass.poisson_ratio));
  const double force = 4.0 / 3.0 * e_star * std::sqrt(kRadius) * std::pow(overlap, 1.5);
  const double expected = h * force / box.volume();
  const Stress measured = stress(sys);
  EXPECT_NEAR(measured.contact(2, 2), expected, 1e-9 * expected);
  EXPECT_NEAR(measured.contact(0, 0), 0.0, 1e-12 * expected);
  EXPECT_EQ(measured.kinetic(2, 2), 0.0);  // at rest
}

TEST(Measurements, SlidingFractionAndStates) {
  const Material glass;
  ParticleSystem g;
  g.add(Vec3(5e-4, 5e-4, 5e-4), kRadius, glass.density, Vec3(-5.0, 0, 0), Vec3::Zero(), 11);
  g.add(Vec3(5e-4, 5e-4, 5e-4 + 2 * kRadius - 2e-6), kRadius, glass.density, Vec3(5.0, 0, 0), Vec3::Zero(), 22);
  DemSystem sys = make(std::move(g), cube(1e-3), 0.01);
  sys.step();
  sys.step();
  const ContactStatistics st = contact_statistics(sys);
  ASSERT_EQ(st.grain_contacts, 1u);
  EXPECT_EQ(st.sliding_contacts, 1u);
  EXPECT_EQ(st.sliding_fraction, 1.0);
  const auto states = sliding_states(sys);
  ASSERT_EQ(states.size(), 1u);
  EXPECT_EQ(states[0].id_i, 11);
  EXPECT_EQ(states[0].id_j, 22);
  EXPECT_EQ(states[0].state, 1);
}

// Without friction every touching contact is at its Coulomb cap of 0 and counts as sliding (docs/dem.md),
// also head-on, where its tangential force is exactly 0: the impact scene's sliding fraction had gone 0, 1,
// 0, 1 with the round-off of that force.
TEST(Measurements, AFrictionlessContactSlidesEvenHeadOn) {
  const Material glass;
  ParticleSystem g;
  g.add(Vec3(5e-4, 5e-4, 5e-4), kRadius, glass.density, Vec3(0, 0, 1.0));
  g.add(Vec3(5e-4, 5e-4, 5e-4 + 2 * kRadius - 2e-6), kRadius, glass.density, Vec3(0, 0, -1.0));
  DemSystem sys = make(std::move(g), cube(1e-3), 0.0);
  sys.step();
  const ContactStatistics st = contact_statistics(sys);
  ASSERT_EQ(st.grain_contacts, 1u);
  EXPECT_EQ(st.sliding_fraction, 1.0);
  sys.for_each_contact([](const ContactView& c) {
    EXPECT_TRUE(c.sliding);
    EXPECT_EQ(c.force_on_i.cross(c.normal).norm(), 0.0);  // head-on: no tangential force at all
  });
}

}  // namespace
}  // namespace pressrig::dem
