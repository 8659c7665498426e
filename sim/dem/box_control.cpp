#include "sim/dem/box_control.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/dem/measurements.hpp"

namespace pressrig::dem {

void BoxControl::validate() const {
  if (!(modulus > 0.0) || !(time_constant > 0.0) || !(max_strain_rate > 0.0))
    throw std::invalid_argument(
        "BoxControl: modulus, time constant and maximum strain rate must be positive");
  for (const auto& a : axes)
    if (!std::isfinite(a.strain_rate) || !std::isfinite(a.target_stress))
      throw std::invalid_argument("BoxControl: strain rates and target stresses must be finite");
  for (const auto& a : axes)
    if (a.mode == AxisMode::stress && a.target_stress < 0.0)
      throw std::invalid_argument(
          "BoxControl: a target stress must be >= 0 (compression is positive): grains without cohesion "
          "cannot be held in tension");
  // every stress axis follows the one pressure: different targets could never all be met
  const AxisControl* first = nullptr;
  for (const auto& a : axes) {
    if (!isotropic || a.mode != AxisMode::stress) continue;
    if (first && a.target_stress != first->target_stress)
      throw std::invalid_argument(
          "BoxControl: an isotropic servo needs the same target stress on every stress axis (the box would "
          "never settle)");
    if (!first) first = &a;
  }
}

bool BoxControl::active() const {
  return std::any_of(axes.begin(), axes.end(),
                     [](const AxisControl& a) { return a.mode != AxisMode::fixed; });
}

BoxChange BoxControl::apply(DemSystem& system, double dt) const {
  if (!active()) return {};
  // the rule the system was built with (DemSystem's constructor checks it only when there are grains)
  const auto& radii = system.particles().radius;
  const double r_max = radii.empty() ? 0.0 : *std::max_element(radii.begin(), radii.end());
  const double minimum = radii.empty() ? 0.0 : Box::min_periodic_length(r_max, system.settings().skin);
  const Stress s = stress(system);
  const Mat3 sigma = s.total();
  const double pressure = sigma.trace() / 3.0;
  Box box = system.box();
  const Vec3 length = box.length();
  for (int k = 0; k < 3; ++k) {
    const AxisControl& a = axes[static_cast<std::size_t>(k)];
    double rate = 0.0;
    if (a.mode == AxisMode::strain_rate) rate = a.strain_rate;
    if (a.mode == AxisMode::stress) {
      const double measured = isotropic ? pressure : sigma(k, k);
      rate = std::clamp((measured - a.target_stress) / (modulus * time_constant), -max_strain_rate,
                        max_strain_rate);
    }
    const double grown = length[k] * std::exp(rate * dt);
    if (!(std::isfinite(grown) && grown > 0.0)) return {k, grown, minimum, true};
    const double centre = 0.5 * (box.lo[k] + box.hi[k]);
    box.lo[k] = centre - 0.5 * grown;
    box.hi[k] = centre + 0.5 * grown;
    // judged on the length the bounds give, which set_box checks again (it can round below `grown`)
    if (box.periodic[k] && !(minimum < box.hi[k] - box.lo[k])) return {k, grown, minimum, false};
  }
  system.set_box(box, true);
  return {};
}

}  // namespace pressrig::dem
