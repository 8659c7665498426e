// A GoogleTest check shared by the DEM thread tests (kept apart from dem_test_scenes.hpp, which the
// benchmarks include without GoogleTest).
#pragma once

#include <gtest/gtest.h>

#include "sim/dem/dem_system.hpp"

namespace pressrig::dem::testing {

// Every grain of `one` and `other` at the same position, velocity and spin, to the bit (a fatal failure names
// the first grain that differs).
inline void expect_identical_grains(const DemSystem& one, const DemSystem& other) {
  const auto& a = one.particles();
  const auto& b = other.particles();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.position[i], b.position[i]) << "grain " << i;
    ASSERT_EQ(a.velocity[i], b.velocity[i]) << "grain " << i;
    ASSERT_EQ(a.angular_velocity[i], b.angular_velocity[i]) << "grain " << i;
  }
}

// Every pair of the neighbour lists of `one` and `other` with the same partner, contact flags, Mindlin spring
// and contact force, to the bit: the state the measurements and the next rebuild see.
inline void expect_identical_contacts(const DemSystem& one, const DemSystem& other) {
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
}

}  // namespace pressrig::dem::testing
