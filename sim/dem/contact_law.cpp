#include "sim/dem/contact_law.hpp"

#include <cmath>
#include <stdexcept>

namespace pressrig::dem {

ContactLaw make_contact_law(const Material& a, const Material& b, const ContactParameters& p,
                            const std::string& owner) {
  a.validate(owner);
  b.validate(owner);
  auto fail = [&](const std::string& what) {
    throw std::invalid_argument("ContactLaw (" + owner + "): " + what);
  };
  if (std::isnan(p.friction) || p.friction < 0.0) fail("friction must be >= 0 (infinity allowed)");
  for (double v : {p.gamma_n, p.gamma_t, p.eta_n0, p.eta_tangential_ratio})
    if (!(v >= 0.0) || !std::isfinite(v)) fail("damping coefficients must be finite and >= 0");
  const PairModuli m = pair_moduli(a, b);
  ContactLaw law;
  law.normal.stiffness = 4.0 / 3.0 * m.e_star;
  law.tangential.stiffness_factor = 8.0 * m.g_star;
  law.tangential.friction = p.friction;
  law.contact_damping = {p.gamma_n, p.gamma_t};
  law.mass_scaled_damping = {p.eta_n0, p.eta_tangential_ratio};
  law.forbid_attraction = p.forbid_attraction;
  return law;
}

void GlobalDrag::validate() const {
  if (!(viscosity >= 0.0) || !std::isfinite(viscosity))
    throw std::invalid_argument("GlobalDrag: viscosity must be finite and >= 0");
  if (!std::isfinite(fixed_coefficient))
    throw std::invalid_argument("GlobalDrag: fixed coefficient must be finite");
}

}  // namespace pressrig::dem
