// Elastic and frictional material of the grains (and of walls), and the effective pair moduli Hertz-Mindlin
// needs. Value types, validated when built (configuration time), immutable afterwards; any thread may read.
#pragma once

#include <string>

namespace pressrig::dem {

struct Material {
  double shear_modulus = 29.0e9;  // G [Pa]; +infinity for a rigid wall
  double poisson_ratio = 0.2;     // nu [-]
  double density = 2500.0;        // rho [kg/m^3]

  double youngs_modulus() const { return 2.0 * shear_modulus * (1.0 + poisson_ratio); }
  // Throws std::invalid_argument naming `owner` when a value is unphysical.
  void validate(const std::string& owner) const;
};

// Effective moduli of a contact between two materials: 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2,
// 1/G* = (2-nu1)/G1 + (2-nu2)/G2 (so that the Mindlin tangential stiffness is 8 G* a).
struct PairModuli {
  double e_star = 0.0;  // [Pa]
  double g_star = 0.0;  // [Pa]
};

// Throws std::invalid_argument when both are rigid (shear modulus +infinity): such a contact has no finite
// stiffness (1/E* = 0) and gave NaN forces. Only a wall may be rigid, against grains that are not.
PairModuli pair_moduli(const Material& a, const Material& b);

}  // namespace pressrig::dem
