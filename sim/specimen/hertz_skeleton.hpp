// The Hertzian granular skeleton shared by the specimen models: uniaxial stress = Y * strain^(3/2).
//
// Y comes from effective-medium theory for a packing of Hertzian spheres (Makse et al. 2004):
//   p = k_n phi Z xi^(3/2) / (6 pi R^(3/2)),  k_n = 4 G / (1 - nu),
// taking the uniaxial strain of the column as the grain-scale strain xi/R, so Y = k_n phi Z / (6 pi).
// Glass (G = 29 GPa, nu = 0.2) at phi = 0.6, Z = 6 gives Y = 2.77e10 Pa. Value type, no state; inline because
// it runs every servo tick.
#pragma once

#include <cmath>
#include <numbers>

namespace pressrig::sim {

inline double effective_medium_modulus(double shear_modulus, double poisson_ratio, double volume_fraction,
                                       double coordination_number) {
  const double normal_stiffness = 4.0 * shear_modulus / (1.0 - poisson_ratio);
  return normal_stiffness * volume_fraction * coordination_number / (6.0 * std::numbers::pi);
}

struct HertzSkeleton {
  double modulus = 0.0;  // Y, Pa

  double stress(double strain) const { return strain > 0.0 ? modulus * strain * std::sqrt(strain) : 0.0; }
  // d stress / d strain, Pa.
  double tangent_modulus(double strain) const { return strain > 0.0 ? 1.5 * modulus * std::sqrt(strain) : 0.0; }
};

}  // namespace pressrig::sim
