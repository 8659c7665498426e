// Vector type of the DEM core. Eigen's fixed-size 3-vector: unaligned (24 bytes), so arrays of it pack
// tightly and every element of a particle's position, velocity, ... sits in one cache line for the neighbour
// gathers.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

namespace pressrig::dem {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

}  // namespace pressrig::dem
