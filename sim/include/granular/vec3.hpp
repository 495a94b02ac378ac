#pragma once
// Fixed-size vector types shared by the whole simulator.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

namespace granular {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

}  // namespace granular

// The solver reads arrays of Vec3 as flat arrays of 3 doubles per entry.
static_assert(sizeof(granular::Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
