// Small scenes shared by the DEM tests: two-body impacts, random periodic packings, and a plate pressing one.
#pragma once

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "sim/dem/dem_state.hpp"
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

// A cup-like scene: 300 grains with friction and contact damping, periodic in x and y, a floor and a plate
// moving down in z, so that grain contacts and wall contacts stick, slide, open and close.
struct PlateScene {
  Material glass;
  ContactLaw law;
  DemSettings settings;

  PlateScene() {
    ContactParameters p;
    p.friction = 0.5;
    p.gamma_n = 2e-3;
    p.gamma_t = 2e-4;
    law = make_contact_law(glass, glass, p, "plate scene");
    settings.time_step = 5e-9;
    settings.skin = 0.2e-4;
    settings.sort_grains = true;  // grain indices change at rebuilds: the state must carry them as they are
  }

  DemSystem build(int threads) const {
    RandomPackingSpec spec;
    spec.n = 300;
    auto [grains, box] = random_packing(spec, glass);
    box.periodic[2] = false;
    Wall floor;
    floor.name = "floor";
    floor.point = box.lo;
    floor.normal = Vec3::UnitZ();
    Wall plate;
    plate.name = "plate";
    plate.point = box.hi;
    plate.normal = -Vec3::UnitZ();
    plate.velocity = Vec3(0.0, 0.0, -0.05);
    DemSettings s = settings;
    s.threads = threads;
    return DemSystem(std::move(grains), box, {floor, plate}, law, law, GlobalDrag{}, s);
  }

  DemSystem restore(DemState state, int threads, double skin = 0.0) const {
    DemSettings s = settings;
    s.threads = threads;
    if (skin > 0.0) s.skin = skin;
    return DemSystem(std::move(state), law, law, GlobalDrag{}, s);
  }
};

}  // namespace pressrig::dem::testing
