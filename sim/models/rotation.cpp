#include "sim/models/rotation.hpp"

#include "sim/models/rotation_lanes.hpp"

namespace sim {

using namespace rotation_lanes;

int extract_rotation(const Mat3& A, Eigen::Quaterniond& q, int max_iter, double tol) {
  double a[9], qq[4] = {q.w(), q.x(), q.y(), q.z()};
  for (int i = 0; i < 9; ++i) a[i] = A(i / 3, i % 3);
  const int it = rotation_iterate<double, bool>(a, qq, true, max_iter, tol);
  q = Eigen::Quaterniond(qq[0], qq[1], qq[2], qq[3]);
  return it;
}

Mat3 rotation_matrix(const Eigen::Quaterniond& q) {
  const double qq[4] = {q.w(), q.x(), q.y(), q.z()};
  double r[9];
  quat_matrix(qq, r);
  Mat3 R;
  store(r, R);
  return R;
}

}  // namespace sim
