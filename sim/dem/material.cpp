#include "sim/dem/material.hpp"

#include <cmath>
#include <stdexcept>

namespace pressrig::dem {

void Material::validate(const std::string& owner) const {
  auto fail = [&](const std::string& what) {
    throw std::invalid_argument("Material (" + owner + "): " + what);
  };
  // +infinity is accepted: a rigid wall (pair_moduli refuses two rigid materials, so rigid grains too).
  if (!(shear_modulus > 0.0)) fail("shear modulus must be positive (infinity: rigid)");
  if (!(poisson_ratio > -1.0 && poisson_ratio < 0.5)) fail("Poisson ratio must lie in (-1, 0.5)");
  if (!(density > 0.0) || !std::isfinite(density)) fail("density must be positive and finite");
}

PairModuli pair_moduli(const Material& a, const Material& b) {
  if (std::isinf(a.shear_modulus) && std::isinf(b.shear_modulus))
    throw std::invalid_argument(
        "two rigid materials (shear modulus infinity) cannot touch: their contact has no finite stiffness; "
        "only "
        "a wall's material may be rigid, and the grains' not");
  const double inv_e = (1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus() +
                       (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus();
  const double inv_g = (2.0 - a.poisson_ratio) / a.shear_modulus + (2.0 - b.poisson_ratio) / b.shear_modulus;
  return {1.0 / inv_e, 1.0 / inv_g};
}

}  // namespace pressrig::dem
