// Stage 1 (detection): Teschner et al. 2003 spatial hashing of vertices, queried by tet boxes.
// In: positions of body A's vertices, body B's positions and tets, a region box, the cell size.
// Out: for each A vertex inside a B tet, the tet (lowest index) and barycentric coordinates.
// Self-collision (A = B, `self_adj` given): a tet holding the vertex or one of its edge
// neighbours never counts. Invariants: identical to the brute-force query on the same input; the
// table is never cleared (entries carry a time stamp); degenerate tets (|6V| <= 1e-12 ℓ³) detect nothing.
#pragma once
#include "sim/mesh/geometry.hpp"
#include "sim/mesh/mesh.hpp"

namespace sim {

class SpatialHash {
 public:
  // Starts a new generation; grows the table to a prime >= 2·expected (never shrinks).
  void begin(double cell_size, size_t expected);
  Eigen::Vector3i cell_of(const Vec3& p) const {
    return Eigen::Vector3i(int(std::floor(p.x() * inv_cell_)), int(std::floor(p.y() * inv_cell_)),
                           int(std::floor(p.z() * inv_cell_)));
  }
  size_t hash(const Eigen::Vector3i& c) const {
    const uint64_t h = (uint64_t(uint32_t(c.x())) * 73856093u) ^ (uint64_t(uint32_t(c.y())) * 19349663u) ^
                       (uint64_t(uint32_t(c.z())) * 83492791u);
    return size_t(h % table_.size());
  }
  void insert(const Eigen::Vector3i& c, int item);
  // Calls f(item) for every item in the bucket of cell c (other cells may share the bucket).
  template <class F>
  void for_each(const Eigen::Vector3i& c, F&& f) const {
    const Bucket& b = table_[hash(c)];
    if (b.stamp != stamp_) return;
    for (int k = b.head; k >= 0; k = next_[k]) f(item_[k]);
  }
  double cell_size() const { return cell_; }
  size_t table_size() const { return table_.size(); }

 private:
  struct Bucket {
    uint32_t stamp = 0;
    int head = -1;
  };
  std::vector<Bucket> table_;
  std::vector<int> next_, item_;
  uint32_t stamp_ = 0;
  double cell_ = 1, inv_cell_ = 1;
};

size_t next_prime(size_t n);

struct PointInTet {
  int vertex;  // vertex of A
  int tet;     // tet of B
  Vec4 bary;   // barycentric coordinates in that tet
};

// Vertices of A inside tets of B, restricted to `region` (the overlap of the two boxes), in
// ascending vertex order. `scratch` is storage reused across calls (no allocation once grown).
// self_adj: null for two bodies; for self-collision (XA = XB) A's edge adjacency, and tets
// sharing a vertex with the point's 1-ring {v} ∪ N(v) are skipped (see sim/METHOD.md).
struct PointsInTetsQuery {
  const MatX3& XA;   // A's positions
  const MatX3& XB;   // B's positions
  const MatX4i& TB;  // B's tets
  Aabb region;       // the overlap of the two boxes
  double cell_size;  // m
  double vol_eps;    // m³: a tet below this volume holds no point
  const Adjacency* self_adj = nullptr;
};
struct PointsInTetsScratch {
  std::vector<int> hit_tet;                   // per A vertex: the tet it was found in, or -1
  std::vector<std::pair<int, Vec4>> found;    // (vertex, barycentric), in tet order
};
void detect_points_in_tets(const PointsInTetsQuery& q, SpatialHash& hash, PointsInTetsScratch& scratch,
                           std::vector<PointInTet>& out);
// Same answer by brute force (every vertex against every tet): the tests' reference.
void detect_points_in_tets_brute(const MatX3& XA, const MatX3& XB, const MatX4i& TB, double vol_eps,
                                 std::vector<PointInTet>& out, const Adjacency* self_adj = nullptr);
// True when one of the n indices is v or a neighbour of v (self-collision exclusion of a tet
// or a triangle near the point's own 1-ring).
bool touches_ring(const int* idx, int n, int v, const Adjacency& adj);
inline bool tet_touches_ring(const MatX4i& T, int t, int v, const Adjacency& adj) {
  const int idx[4] = {T(t, 0), T(t, 1), T(t, 2), T(t, 3)};
  return touches_ring(idx, 4, v, adj);
}

}  // namespace sim
