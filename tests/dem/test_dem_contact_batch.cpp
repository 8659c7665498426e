// The batched (SIMD) contact kernel against the one-contact law it vectorizes: for random contacts, sticking
// and slipping, with fresh, turning and strongly turned springs, under each damping form and friction limit,
// evaluate_batch must give exactly the bits of ContactLaw::evaluate.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "sim/dem/contact_batch.hpp"

namespace pressrig::dem {
namespace {

struct Case {
  Vec3 branch, relative_velocity, spins, spring;
  double radius_i, radius_j, mass_i, mass_j;
};

std::vector<Case> random_contacts(std::size_t count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), fraction(0.0, 1.0);
  auto direction = [&] {
    Vec3 v(unit(rng), unit(rng), unit(rng));
    return Vec3(v / v.norm());
  };
  std::vector<Case> cases;
  for (std::size_t c = 0; c < count; ++c) {
    Case k;
    k.radius_i = 1e-4 * (0.8 + 0.4 * fraction(rng));
    k.radius_j = 1e-4 * (0.8 + 0.4 * fraction(rng));
    k.mass_i = 2500.0 * 4.0 / 3.0 * std::numbers::pi * std::pow(k.radius_i, 3);
    k.mass_j = 2500.0 * 4.0 / 3.0 * std::numbers::pi * std::pow(k.radius_j, 3);
    const double overlap = 1e-6 * std::pow(10.0, -3.0 * fraction(rng));  // 1e-9 .. 1e-6 m
    const Vec3 n = direction();
    k.branch = (k.radius_i + k.radius_j - overlap) * n;
    k.relative_velocity = 1e-2 * unit(rng) * direction();
    k.spins = 1e-2 * unit(rng) * direction();
    // The stored spring: none, in the plane with a slight tilt (series branch), or strongly tilted (square
    // root branch); its size ranges from well inside the Coulomb cap to far beyond it.
    const double size = std::pow(10.0, -3.0 + 4.0 * fraction(rng));  // 1e-3 .. 10 N
    const Vec3 in_plane = (direction() - direction().dot(n) * n).normalized();
    switch (c % 3) {
      case 0: k.spring = Vec3::Zero(); break;
      case 1: k.spring = size * (in_plane + 1e-6 * n); break;
      default: k.spring = size * (in_plane + 0.3 * n); break;
    }
    cases.push_back(k);
  }
  return cases;
}

// What the force loop computes for one contact with the per-contact law (the wall path uses it too).
struct Reference {
  Vec3 force, torque_i, torque_j, spring;
  std::uint8_t sliding;
};

Reference one_at_a_time(const ContactLaw& law, double dt, const Case& k) {
  const double distance = std::sqrt(k.branch.squaredNorm());
  ContactGeometry g;
  g.normal = k.branch * (1.0 / distance);
  g.overlap = (k.radius_i + k.radius_j) - distance;
  g.effective_radius = k.radius_i * k.radius_j / (k.radius_i + k.radius_j);
  g.effective_mass = k.mass_i * k.mass_j / (k.mass_i + k.mass_j);
  g.contact_radius = std::sqrt(g.effective_radius * g.overlap);
  g.normal_velocity = k.relative_velocity.dot(g.normal);
  g.tangential_velocity = k.relative_velocity - g.normal_velocity * g.normal + g.normal.cross(k.spins);
  TangentialHistory history{k.spring};
  Reference r;
  const ContactLaw::Result result = law.evaluate(g, dt, history, r.sliding);
  r.force = result.normal_force * g.normal + result.tangential_force;
  const Vec3 moment = g.normal.cross(result.tangential_force);
  r.torque_i = -(k.radius_i - 0.5 * g.overlap) * moment;
  r.torque_j = -(k.radius_j - 0.5 * g.overlap) * moment;
  r.spring = history.elastic_force;
  return r;
}

ContactLaw law_with(double friction, double eta_n0, double gamma_n, double gamma_t, bool forbid_attraction) {
  ContactParameters p;
  p.friction = friction;
  p.eta_n0 = eta_n0;
  p.gamma_n = gamma_n;
  p.gamma_t = gamma_t;
  p.forbid_attraction = forbid_attraction;
  const Material glass;
  return make_contact_law(glass, glass, p, "batch test");
}

void expect_batch_matches_one_at_a_time(const ContactLaw& law, unsigned seed) {
  const double dt = 1e-8;
  const std::vector<Case> cases = random_contacts(3 * ContactBatch::capacity + 17, seed);
  std::size_t slipping = 0, sticking = 0;
  ContactBatch batch;
  for (std::size_t first = 0; first < cases.size(); first += ContactBatch::capacity) {
    batch.size = 0;
    for (std::size_t q = first; q < cases.size() && !batch.full(); ++q) {
      const Case& k = cases[q];
      const std::size_t c = batch.size++;
      batch.branch_x[c] = k.branch.x();
      batch.branch_y[c] = k.branch.y();
      batch.branch_z[c] = k.branch.z();
      batch.distance_sq[c] = k.branch.squaredNorm();
      batch.radius_i[c] = k.radius_i;
      batch.radius_j[c] = k.radius_j;
      batch.mass_i[c] = k.mass_i;
      batch.mass_j[c] = k.mass_j;
      batch.velocity_x[c] = k.relative_velocity.x();
      batch.velocity_y[c] = k.relative_velocity.y();
      batch.velocity_z[c] = k.relative_velocity.z();
      batch.spin_x[c] = k.spins.x();
      batch.spin_y[c] = k.spins.y();
      batch.spin_z[c] = k.spins.z();
      batch.spring_x[c] = k.spring.x();
      batch.spring_y[c] = k.spring.y();
      batch.spring_z[c] = k.spring.z();
    }
    evaluate_batch(law, dt, batch);
    for (std::size_t c = 0; c < batch.size; ++c) {
      const Reference r = one_at_a_time(law, dt, cases[first + c]);
      const std::string where = "contact " + std::to_string(first + c);
      ASSERT_EQ(Vec3(batch.force_x[c], batch.force_y[c], batch.force_z[c]), r.force) << where;
      ASSERT_EQ(Vec3(batch.torque_i_x[c], batch.torque_i_y[c], batch.torque_i_z[c]), r.torque_i) << where;
      ASSERT_EQ(Vec3(batch.torque_j_x[c], batch.torque_j_y[c], batch.torque_j_z[c]), r.torque_j) << where;
      ASSERT_EQ(Vec3(batch.spring_x[c], batch.spring_y[c], batch.spring_z[c]), r.spring) << where;
      ASSERT_EQ(batch.sliding[c], r.sliding) << where;
      (r.sliding ? slipping : sticking) += 1;
    }
  }
  if (std::isfinite(law.tangential.friction) && law.tangential.friction > 0.0) {
    EXPECT_GT(slipping, 10u) << "the cases should exercise the Coulomb cap";
    EXPECT_GT(sticking, 10u);
  }
}

TEST(ContactBatch, MatchesTheOneContactLawWithLammpsDamping) {
  expect_batch_matches_one_at_a_time(law_with(0.3, 1.0e11, 0.0, 0.0, true), 1);
}

TEST(ContactBatch, MatchesTheOneContactLawWithThePapersDamping) {
  expect_batch_matches_one_at_a_time(law_with(0.3, 0.0, 2e-3, 2e-4, true), 2);
}

TEST(ContactBatch, MatchesTheOneContactLawWithBothDampingsAndAttraction) {
  expect_batch_matches_one_at_a_time(law_with(0.5, 1.0e11, 2e-3, 2e-4, false), 3);
}

TEST(ContactBatch, MatchesTheOneContactLawWhenFrictionlessOrNeverSlipping) {
  expect_batch_matches_one_at_a_time(law_with(0.0, 1.0e11, 0.0, 0.0, true), 4);
  expect_batch_matches_one_at_a_time(
      law_with(std::numeric_limits<double>::infinity(), 1.0e11, 0.0, 0.0, true), 5);
}

}  // namespace
}  // namespace pressrig::dem
