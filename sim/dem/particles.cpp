#include "sim/dem/particles.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace pressrig::dem {

std::size_t ParticleSystem::add(const Vec3& x, double radius_m, double density, const Vec3& v,
                                const Vec3& omega, std::int64_t caller_id) {
  if (!(radius_m > 0.0) || !std::isfinite(radius_m))
    throw std::invalid_argument("ParticleSystem::add: radius must be positive, got " +
                                std::to_string(radius_m));
  if (!(density > 0.0) || !std::isfinite(density))
    throw std::invalid_argument("ParticleSystem::add: density must be positive, got " +
                                std::to_string(density));
  if (!x.allFinite() || !v.allFinite() || !omega.allFinite())
    throw std::invalid_argument("ParticleSystem::add: non-finite position or velocity");
  const double m = density * 4.0 / 3.0 * std::numbers::pi * radius_m * radius_m * radius_m;
  position.push_back(x);
  velocity.push_back(v);
  angular_velocity.push_back(omega);
  force.push_back(Vec3::Zero());
  torque.push_back(Vec3::Zero());
  radius.push_back(radius_m);
  mass.push_back(m);
  inv_mass.push_back(1.0 / m);
  inv_inertia.push_back(1.0 / (0.4 * m * radius_m * radius_m));
  image.push_back({0, 0, 0});
  id.push_back(caller_id < 0 ? static_cast<std::int64_t>(radius.size()) : caller_id);
  return radius.size() - 1;
}

void ParticleSystem::reserve(std::size_t count) {
  for (auto* vectors : {&position, &velocity, &angular_velocity, &force, &torque}) vectors->reserve(count);
  for (auto* scalars : {&radius, &mass, &inv_mass, &inv_inertia}) scalars->reserve(count);
  image.reserve(count);
  id.reserve(count);
}

Vec3 ParticleSystem::unwrapped(std::size_t i, const Vec3& box_length) const {
  const auto& im = image[i];
  return position[i] + Vec3(im[0] * box_length.x(), im[1] * box_length.y(), im[2] * box_length.z());
}

}  // namespace pressrig::dem
