#include "rotation.hpp"

#include <cmath>

namespace sim {
namespace {

// exp([δ]×) as a quaternion; Taylor series below 1e-4 rad (terms beyond are under round-off).
Eigen::Quaterniond quat_exp(const Vec3& d) {
  const double w2 = d.squaredNorm();
  double c, s;  // cos(w/2), sin(w/2)/w
  if (w2 < 1e-8) {
    c = 1.0 - w2 / 8.0;
    s = 0.5 - w2 / 48.0;
  } else {
    const double w = std::sqrt(w2);
    c = std::cos(0.5 * w);
    s = std::sin(0.5 * w) / w;
  }
  return Eigen::Quaterniond(c, s * d.x(), s * d.y(), s * d.z());
}

}  // namespace

int extract_rotation(const Mat3& A, Eigen::Quaterniond& q, int max_iter, double tol) {
  const double scale = A.norm();
  if (!(scale > 0) || !std::isfinite(scale)) return 0;  // nothing to rotate towards: keep q
  const double tol2 = tol * tol;
  int it = 0;
  while (it < max_iter) {
    ++it;
    const Mat3 S = q.toRotationMatrix().transpose() * A;
    const Vec3 tau(S(2, 1) - S(1, 2), S(0, 2) - S(2, 0), S(1, 0) - S(0, 1));
    const double tr = S.trace();
    // G = tr S·I − sym S. Positive definite by Sylvester's criterion, with margins relative to
    // the matrix's own scale, or the scalar step is taken.
    Mat3 G = -0.5 * (S + S.transpose());
    G.diagonal().array() += tr;
    const double m1 = G(0, 0), m2 = G(0, 0) * G(1, 1) - G(0, 1) * G(1, 0), m3 = G.determinant();
    Vec3 d;
    bool newton = false;
    if (m1 > 1e-3 * scale && m2 > 1e-6 * scale * scale && m3 > 1e-9 * scale * scale * scale) {
      d = G.inverse() * tau;
      newton = d.squaredNorm() <= 0.25;
    }
    if (!newton) d = tau / (std::abs(tr) + 1e-9 * scale);
    const double d2 = d.squaredNorm();
    if (d2 < tol2) break;
    q = q * quat_exp(d);
    q.normalize();
    // After a Newton step of |d| the error left is ≈ 0.6·|d|³ (measured: third order near a
    // symmetric stretch, constant ≤ 0.62 up to 40 % strain; tests/test_rotation.cpp): with
    // |d|³ < tol it is below the tolerance already, so no iteration is spent to confirm it.
    if (newton && d2 * std::sqrt(d2) < tol) break;
  }
  return it;
}

}  // namespace sim
