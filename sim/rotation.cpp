#include "rotation.hpp"

#include <cmath>

namespace sim {
namespace {

// exp([δ]×) as a quaternion; Taylor series to w⁴ below 1e-2 rad: the first term left out is
// w⁶/46080 < 2.2e-17 in cos(w/2) and w⁶/645120 < 1.6e-18 in sin(w/2)/w, under round-off. A warm-
// started step's update is almost always that small, and sin/cos were a third of its cost.
Eigen::Quaterniond quat_exp(const Vec3& d) {
  const double w2 = d.squaredNorm();
  double c, s;  // cos(w/2), sin(w/2)/w
  if (w2 < 1e-4) {
    c = 1.0 + w2 * (-1.0 / 8.0 + w2 * (1.0 / 384.0));
    s = 0.5 + w2 * (-1.0 / 48.0 + w2 * (1.0 / 3840.0));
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
    // G is symmetric: [g00 g01 g02; g01 g11 g12; g02 g12 g22]; its adjugate gives both the
    // leading minors and the Newton step G⁻¹τ = adj(G)·τ / det G.
    const double g00 = tr - S(0, 0), g11 = tr - S(1, 1), g22 = tr - S(2, 2);
    const double g01 = -0.5 * (S(0, 1) + S(1, 0)), g02 = -0.5 * (S(0, 2) + S(2, 0)),
                 g12 = -0.5 * (S(1, 2) + S(2, 1));
    const double c00 = g11 * g22 - g12 * g12, c01 = g02 * g12 - g01 * g22, c02 = g01 * g12 - g02 * g11;
    const double m1 = g00, m2 = g00 * g11 - g01 * g01, m3 = g00 * c00 + g01 * c01 + g02 * c02;
    Vec3 d;
    bool newton = false;
    if (m1 > 1e-3 * scale && m2 > 1e-6 * scale * scale && m3 > 1e-9 * scale * scale * scale) {
      const double c11 = g00 * g22 - g02 * g02, c12 = g01 * g02 - g00 * g12;
      d = Vec3(c00 * tau.x() + c01 * tau.y() + c02 * tau.z(),
               c01 * tau.x() + c11 * tau.y() + c12 * tau.z(),
               c02 * tau.x() + c12 * tau.y() + m2 * tau.z()) / m3;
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
