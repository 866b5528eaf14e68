// The body-centred cubic lattice both procedural meshers start from: corners (i,j,k) in [0,n]^3
// and cube centres (i+½, j+½, k+½) in [0,n)^3 over a box, spacing h. Each pair of face-adjacent
// centres spans 4 tets with the 4 edges of the shared face, so every tet has two "long" edges of
// length h (centre–centre, corner–corner) and four "short" ones of length h·√3/2 (centre–corner).
#pragma once
#include <array>

#include "sim/mesh/mesh.hpp"

namespace sim {

struct BccLattice {
  Vec3 lo;
  double h;
  Eigen::Vector3i n;  // cubes per axis

  BccLattice(const Vec3& lo_, const Vec3& hi, double h_)
      : lo(lo_), h(h_), n(((hi - lo_) / h_).array().ceil().cast<int>().matrix()) {}

  long long corners() const { return static_cast<long long>(n.x() + 1) * (n.y() + 1) * (n.z() + 1); }
  long long size() const { return corners() + static_cast<long long>(n.x()) * n.y() * n.z(); }
  long long corner_id(int i, int j, int k) const {
    return (static_cast<long long>(i) * (n.y() + 1) + j) * (n.z() + 1) + k;
  }
  long long centre_id(int i, int j, int k) const {
    return corners() + (static_cast<long long>(i) * n.y() + j) * n.z() + k;
  }
  bool is_centre(long long id) const { return id >= corners(); }
  Vec3 pos(long long id) const {
    if (id < corners()) {
      const long long k = id % (n.z() + 1), j = (id / (n.z() + 1)) % (n.y() + 1), i = id / ((n.z() + 1) * (n.y() + 1));
      return lo + h * Vec3(double(i), double(j), double(k));
    }
    id -= corners();
    const long long k = id % n.z(), j = (id / n.z()) % n.y(), i = id / (static_cast<long long>(n.z()) * n.y());
    return lo + h * Vec3(i + 0.5, j + 0.5, k + 0.5);
  }

  // Calls f(std::array<long long, 4>) for every lattice tet, in a fixed order.
  template <class F>
  void for_each_tet(F&& f) const {
    for (int i = 0; i < n.x(); ++i)
      for (int j = 0; j < n.y(); ++j)
        for (int k = 0; k < n.z(); ++k)
          for (int ax = 0; ax < 3; ++ax) {
            const int i2 = i + (ax == 0), j2 = j + (ax == 1), k2 = k + (ax == 2);
            if (i2 >= n.x() || j2 >= n.y() || k2 >= n.z()) continue;
            const long long c1 = centre_id(i, j, k), c2 = centre_id(i2, j2, k2);
            long long q[4];  // the shared face's corners, in cyclic order
            for (int m = 0; m < 4; ++m) {
              const int du = (m == 1 || m == 2), dv = (m >= 2);
              int c[3] = {i + (ax == 0), j + (ax == 1), k + (ax == 2)};
              const int u = ax == 0 ? 1 : 0, v = ax == 2 ? 1 : 2;  // the face's two axes, in order
              c[u] += du;
              c[v] += dv;
              q[m] = corner_id(c[0], c[1], c[2]);
            }
            for (int m = 0; m < 4; ++m) f(std::array<long long, 4>{c1, c2, q[m], q[(m + 1) % 4]});
          }
  }
};

}  // namespace sim
