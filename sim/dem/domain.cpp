#include "sim/dem/domain.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace pressrig::dem {

void Box::validate() const {
  if (!lo.allFinite() || !hi.allFinite()) throw std::invalid_argument("Box: bounds must be finite");
  for (int k = 0; k < 3; ++k)
    if (!(hi[k] > lo[k])) throw std::invalid_argument("Box: hi must exceed lo on axis " + std::to_string(k));
}

void Box::check_periodic_room(double max_radius, double skin) const {
  const Vec3 l = length();
  for (int k = 0; k < 3; ++k)
    if (periodic[k] && !(min_periodic_length(max_radius, skin) < l[k])) {
      char text[200];
      std::snprintf(
          text, sizeof text,
          "Box: periodic axis %d is %.4g m long: too short for its largest grain (r = %.4g m) with the "
          "skin (%.4g m); it needs more than 2 (2 r + skin)",
          k, l[k], max_radius, skin);
      throw std::invalid_argument(text);
    }
}

void Wall::validate() const {
  if (!point.allFinite() || !velocity.allFinite())
    throw std::invalid_argument("Wall " + name + ": point and velocity must be finite");
  if (std::abs(normal.norm() - 1.0) > 1e-9)
    throw std::invalid_argument("Wall " + name + ": normal (cylinder: axis) must be a unit vector");
  if (shape == WallShape::cylinder && !(radius > 0.0 && std::isfinite(radius)))
    throw std::invalid_argument("Wall " + name + ": cylinder radius must be positive");
}

}  // namespace pressrig::dem
