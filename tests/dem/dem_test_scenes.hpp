// Small scenes shared by the DEM tests: two-body impacts and random periodic packings.
#pragma once

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "sim/dem/dem_system.hpp"

namespace pressrig::dem::testing {

inline double sphere_mass(double radius, double density) {
  return density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
}

// A non-periodic box large enough never to matter.
inline Box open_box(double half_width) {
  Box box;
  box.lo = Vec3::Constant(-half_width);
  box.hi = Vec3::Constant(half_width);
  box.periodic = {false, false, false};
  return box;
}

inline ContactLaw law_for(const Material& a, const Material& b, const ContactParameters& p) {
  return make_contact_law(a, b, p, "test");
}

// A random granular gas of `n` non-overlapping grains (random sequential addition: phi must stay below ~0.35) (radius r +- 5 %) in a periodic cube at volume fraction
// phi, with random velocities and spins so that contacts open, close, stick and slide.
struct RandomPackingSpec {
  std::size_t n = 200;
  double radius = 1e-4;
  double volume_fraction = 0.35;
  double speed = 5.0;  // [m/s]
  unsigned seed = 7;
};

inline std::pair<ParticleSystem, Box> random_packing(const RandomPackingSpec& spec, const Material& m) {
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double mean_volume = 4.0 / 3.0 * std::numbers::pi * std::pow(spec.radius, 3);
  const double length = std::cbrt(static_cast<double>(spec.n) * mean_volume / spec.volume_fraction);
  Box box;
  box.lo = Vec3::Zero();
  box.hi = Vec3::Constant(length);
  ParticleSystem p;
  for (std::size_t i = 0; i < spec.n; ++i) {
    Vec3 x;
    const double r = spec.radius * (0.95 + 0.1 * u(rng));
    for (bool overlapping = true; overlapping;) {  // random sequential addition, minimum-image distances
      x = Vec3(u(rng) * length, u(rng) * length, u(rng) * length);
      overlapping = false;
      for (std::size_t j = 0; j < p.size() && !overlapping; ++j) {
        Vec3 d = x - p.position[j];
        for (int k = 0; k < 3; ++k) d[k] -= length * std::round(d[k] / length);
        overlapping = d.norm() < r + p.radius[j];
      }
    }
    const Vec3 v = spec.speed * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    const Vec3 w = (spec.speed / spec.radius) * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    p.add(x, r, m.density, v, w);
  }
  return {std::move(p), box};
}

}  // namespace pressrig::dem::testing
