// Random rotations and stretches for the rotation and per-tet kernel tests.
#pragma once
#include <random>

#include "sim/base/types.hpp"

namespace sim::test {

inline Mat3 random_rotation(std::mt19937& rng, double max_angle) {
  std::uniform_real_distribution<double> u(-1, 1);
  Vec3 axis(u(rng), u(rng), u(rng));
  return Eigen::AngleAxisd(max_angle * std::abs(u(rng)), axis.normalized()).toRotationMatrix();
}

// A = R·S with S symmetric positive definite, principal stretches within 1 ± strain.
inline Mat3 stretched(std::mt19937& rng, const Mat3& R, double strain) {
  std::uniform_real_distribution<double> u(-1, 1);
  const Mat3 Q = random_rotation(rng, 3.14159);
  const Vec3 s(1 + strain * u(rng), 1 + strain * u(rng), 1 + strain * u(rng));
  return R * Q * s.asDiagonal() * Q.transpose();
}

}  // namespace sim::test
