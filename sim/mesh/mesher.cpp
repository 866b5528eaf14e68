#include "sim/mesh/mesher.hpp"

#include "sim/mesh/bcc.hpp"
#include "sim/mesh/stuffing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <unordered_map>

namespace sim {

double sdf_sphere(const Vec3& p, double r) { return p.norm() - r; }

double sdf_ellipsoid(const Vec3& p, const Vec3& r) {
  // Inigo Quilez's bound: exact sign, distance accurate near the surface.
  double k0 = (p.array() / r.array()).matrix().norm();
  double k1 = (p.array() / (r.array() * r.array())).matrix().norm();
  if (k1 < 1e-300) return -r.minCoeff();
  return k0 * (k0 - 1.0) / k1;
}

double sdf_box(const Vec3& p, const Vec3& half) {
  Vec3 q = p.cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

static double smooth_max(double a, double b, double k) {
  double h = std::clamp(0.5 - 0.5 * (b - a) / k, 0.0, 1.0);
  return a * h + b * (1 - h) + k * h * (1 - h);
}

double sdf_kidney(const Vec3& p, double s) {
  // Parabolic bend: the ends move 1 cm toward −y.
  const double kappa = 0.010 / (0.055 * 0.055) / s;
  Vec3 q(p.x(), p.y() + kappa * p.x() * p.x(), p.z());
  double body = sdf_ellipsoid(q, Vec3(0.055, 0.030, 0.015) * s);
  // Hilum notch: a sphere cut out of the concave side.
  double notch = sdf_sphere(p - Vec3(0.0, -0.034 * s, 0.0), 0.016 * s);
  return smooth_max(body, -notch, 0.004 * s);
}

Vec3 kidney_half_extent(double s) { return Vec3(0.056, 0.032, 0.016) * s; }

namespace {

double min_dihedral(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  auto ang = dihedral_angles(a, b, c, d);
  return *std::min_element(ang.begin(), ang.end());
}

Vec3 sdf_grad(const Sdf& f, const Vec3& p, double eps) {
  Vec3 g;
  for (int k = 0; k < 3; ++k) {
    Vec3 e = Vec3::Zero();
    e[k] = eps;
    g[k] = (f(p + e) - f(p - e)) / (2 * eps);
  }
  return g;
}

}  // namespace

TetMesh mesh_sdf(const Sdf& sdf, const Vec3& lo_in, const Vec3& hi_in, const MesherOptions& opt) {
  const double h = opt.h;
  const Vec3 lo = lo_in - Vec3::Constant(h), hi = hi_in + Vec3::Constant(h);
  const BccLattice L(lo, hi, h);
  std::vector<std::array<long long, 4>> tets;
  L.for_each_tet([&](const std::array<long long, 4>& t) {
    const Vec3 cen = 0.25 * (L.pos(t[0]) + L.pos(t[1]) + L.pos(t[2]) + L.pos(t[3]));
    if (sdf(cen) < 0) tets.push_back(t);
  });
  std::unordered_map<long long, int> idmap;
  std::vector<Vec3> verts;
  TetMesh m;
  m.T.resize(static_cast<int>(tets.size()), 4);
  for (size_t t = 0; t < tets.size(); ++t)
    for (int a = 0; a < 4; ++a) {
      auto [it, ok] = idmap.emplace(tets[t][a], static_cast<int>(verts.size()));
      if (ok) verts.push_back(L.pos(tets[t][a]));
      m.T(static_cast<int>(t), a) = it->second;
    }
  m.V.resize(static_cast<int>(verts.size()), 3);
  for (size_t i = 0; i < verts.size(); ++i) m.V.row(static_cast<int>(i)) = verts[i].transpose();
  for (int t = 0; t < m.T.rows(); ++t)
    if (tet_signed_volume(row3(m.V, m.T(t, 0)), row3(m.V, m.T(t, 1)), row3(m.V, m.T(t, 2)), row3(m.V, m.T(t, 3))) < 0)
      std::swap(m.T(t, 2), m.T(t, 3));
  if (m.T.rows() == 0) return m;

  // Snap boundary vertices toward the zero level set, guarded by tet quality.
  MatX3i F = boundary_faces(m.T);
  std::vector<char> on_surface(m.V.rows(), 0);
  for (int f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) on_surface[F(f, k)] = 1;
  std::vector<std::vector<int>> vt(m.V.rows());
  for (int t = 0; t < m.T.rows(); ++t)
    for (int a = 0; a < 4; ++a) vt[m.T(t, a)].push_back(t);
  const double min_rad = opt.min_dihedral_deg * M_PI / 180.0;
  auto ok_around = [&](int v) {
    for (int t : vt[v]) {
      Vec3 p[4];
      for (int a = 0; a < 4; ++a) p[a] = row3(m.V, m.T(t, a));
      if (tet_signed_volume(p[0], p[1], p[2], p[3]) <= 0.05 * h * h * h / 12.0) return false;
      if (min_dihedral(p[0], p[1], p[2], p[3]) < min_rad) return false;
    }
    return true;
  };
  for (int pass = 0; pass < opt.snap_passes; ++pass) {
    for (int v = 0; v < m.V.rows(); ++v) {
      if (!on_surface[v]) continue;
      Vec3 p = row3(m.V, v);
      double d = sdf(p);
      if (std::abs(d) < 1e-4 * h) continue;
      Vec3 g = sdf_grad(sdf, p, 1e-3 * h);
      double g2 = g.squaredNorm();
      if (!(g2 > 1e-12)) continue;
      Vec3 target = p - d * g / g2;
      if ((target - p).norm() > 0.75 * h) target = p + 0.75 * h * (target - p).normalized();
      for (double frac : {1.0, 0.5, 0.25}) {
        m.V.row(v) = (p + frac * (target - p)).transpose();
        if (ok_around(v)) break;
        m.V.row(v) = p.transpose();
      }
    }
  }
  return m;
}

TetMesh mesh_shape(const ShapeSpec& s, long long max_tets) {
  Sdf f;
  Vec3 half;
  if (s.shape == "sphere") {
    double r = s.size.x();
    f = [r](const Vec3& p) { return sdf_sphere(p, r); };
    half = Vec3::Constant(r);
  } else if (s.shape == "ellipsoid") {
    Vec3 r = s.size;
    f = [r](const Vec3& p) { return sdf_ellipsoid(p, r); };
    half = r;
  } else if (s.shape == "box") {
    Vec3 r = s.size;
    f = [r](const Vec3& p) { return sdf_box(p, r); };
    half = r;
  } else if (s.shape == "kidney") {
    double sc = s.size.x();
    f = [sc](const Vec3& p) { return sdf_kidney(p, sc); };
    half = kidney_half_extent(sc);
  } else {
    throw InputError("shape: expected one of sphere, ellipsoid, kidney, box; found '" + s.shape + "'");
  }
  if (!(s.h > 0) || !(half.minCoeff() > 0)) throw InputError("shape: expected positive size and spacing h");
  if (!std::isfinite(s.h) || !half.allFinite()) throw InputError("shape: expected finite size and spacing h");
  // The bound is on the whole lattice before it is cut to the shape: 12 tets per cell, mesh_sdf's
  // ceil(2·half/h) + 2 cells an axis (a thin axis must not hide a huge one). It is formed in log
  // space, since for absurd sizes or spacings the product would overflow (inf, or inf / inf = NaN)
  // and a cast of a count beyond int's range is undefined behaviour (the scene fuzzer found that).
  double log10_est = std::log10(12.0);
  for (int k = 0; k < 3; ++k) {
    const double l = std::log10(half[k]) - std::log10(s.h);  // log10(half / h), finite
    log10_est += l > 15 ? l + std::log10(2.0) : std::log10(std::ceil(2.0 * std::pow(10.0, l)) + 2.0);
  }
  if (!(log10_est <= std::log10(static_cast<double>(max_tets)))) {
    char count[40];
    if (log10_est < 300) std::snprintf(count, sizeof count, "about %.3g", std::pow(10.0, log10_est));
    else std::snprintf(count, sizeof count, "more than 1e300");
    std::ostringstream hs;
    hs << s.h;
    throw InputError("shape: spacing h=" + hs.str() + " gives a lattice of " + count +
                     " tets before cutting; expected at most " + std::to_string(max_tets));
  }
  if (s.mesher == "stuffing") {
    StuffingOptions o;
    o.h = s.h;
    return mesh_sdf_stuffed(f, -half, half, o);
  }
  if (s.mesher != "lattice") throw InputError("mesher: expected lattice or stuffing; found '" + s.mesher + "'");
  MesherOptions o;
  o.h = s.h;
  return mesh_sdf(f, -half, half, o);
}

}  // namespace sim

namespace sim {
TetMesh grid_box(const Vec3& lo, const Vec3& hi, int nx, int ny, int nz) {
  TetMesh m;
  auto id = [&](int i, int j, int k) { return (i * (ny + 1) + j) * (nz + 1) + k; };
  m.V.resize((nx + 1) * (ny + 1) * (nz + 1), 3);
  for (int i = 0; i <= nx; ++i)
    for (int j = 0; j <= ny; ++j)
      for (int k = 0; k <= nz; ++k)
        m.V.row(id(i, j, k)) << lo.x() + (hi.x() - lo.x()) * i / nx, lo.y() + (hi.y() - lo.y()) * j / ny,
            lo.z() + (hi.z() - lo.z()) * k / nz;
  // Kuhn: the 6 monotone paths from corner 0 to corner 7 (bit 0 = x, 1 = y, 2 = z).
  static constexpr int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  m.T.resize(nx * ny * nz * 6, 4);
  int t = 0;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k)
        for (auto& p : perms) {
          int c[3] = {0, 0, 0};
          m.T(t, 0) = id(i, j, k);
          for (int s = 0; s < 3; ++s) {
            c[p[s]] = 1;
            m.T(t, s + 1) = id(i + c[0], j + c[1], k + c[2]);
          }
          if (tet_signed_volume(row3(m.V, m.T(t, 0)), row3(m.V, m.T(t, 1)), row3(m.V, m.T(t, 2)),
                                row3(m.V, m.T(t, 3))) < 0)
            std::swap(m.T(t, 2), m.T(t, 3));
          ++t;
        }
  return m;
}
}  // namespace sim
