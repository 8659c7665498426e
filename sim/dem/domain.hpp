// The simulation domain: an axis-aligned box, each axis periodic or bounded, plus flat walls.
// Lifecycle: configured before the run; a DemSystem owns it. The box lengths may be changed between steps
// (strain control) by the thread driving the run; the force loop only reads it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/dem/vec3.hpp"

namespace pressrig::dem {

// How messages name axis k (0, 1, 2) of the box.
inline const char* axis_name(std::size_t k) {
  static const char* const names[3] = {"x", "y", "z"};
  return k < 3 ? names[k] : "?";
}

struct Box {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Ones();
  std::array<bool, 3> periodic{true, true, true};

  Vec3 length() const { return hi - lo; }
  double volume() const {
    const Vec3 l = length();
    return l.x() * l.y() * l.z();
  }
  void validate() const;  // throws std::invalid_argument("Box: ...")
  // What a periodic axis must be longer than for a grain of `max_radius` with this skin: a grain must not
  // meet two images of one partner, so L > 2 (2 r + skin).
  static double min_periodic_length(double max_radius, double skin) {
    return 2.0 * (2.0 * max_radius + skin);
  }
  // Throws std::invalid_argument("Box: ...") when a periodic axis is not longer than that.
  void check_periodic_room(double max_radius, double skin) const;
};

enum class WallShape : std::uint8_t { plane, cylinder };

// A wall: a plane (grains on the side `normal` points to) or the inside of a cylinder (axis through `point`
// along `normal`, radius `radius`: the cup). A grain touches it when its distance to the surface is below its
// radius; contacts use R* = r (the cylinder is treated as locally flat: R_cylinder >> r). The wall may
// translate with `velocity` (moving plate).
struct Wall {
  WallShape shape = WallShape::plane;
  Vec3 point = Vec3::Zero();     // a point of the plane / of the cylinder axis [m]
  Vec3 normal = Vec3::UnitZ();   // plane: unit normal into the grains' side; cylinder: unit axis
  double radius = 0.0;           // cylinder radius [m]
  Vec3 velocity = Vec3::Zero();  // [m/s]
  std::string name = "wall";

  // Distance from the surface to x on the grains' side; `towards_grain` gets the unit normal from the surface
  // to the grain.
  double surface_distance(const Vec3& x, Vec3& towards_grain) const {
    return surface_distance(x, point, towards_grain);
  }
  // The same with the wall moved to `at` (the force loop's position of the wall within a run of steps).
  double surface_distance(const Vec3& x, const Vec3& at, Vec3& towards_grain) const {
    if (shape == WallShape::plane) {
      towards_grain = normal;
      return (x - at).dot(normal);
    }
    const Vec3 offset = x - at;
    const Vec3 radial = offset - offset.dot(normal) * normal;
    const double rho = radial.norm();
    towards_grain = rho > 0.0 ? Vec3(-radial / rho) : Vec3(normal.unitOrthogonal());
    return radius - rho;
  }
  void validate() const;  // throws std::invalid_argument("Wall <name>: ...")
};
using FlatWall = Wall;  // most walls are planes

}  // namespace pressrig::dem
