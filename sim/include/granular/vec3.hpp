#pragma once
// Fixed-size vector types shared by the whole simulator.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

namespace granular {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

}  // namespace granular
