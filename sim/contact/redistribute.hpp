// Stages 3 and 4: breadth-first redistribution of the stage-2 forces over a body's mesh graph.
// In: positions X, edge adjacency, the colliding points (ascending) with depths, forces F (#V×3,
// non-zero only at colliding points), attenuation λ, stage 3's share ramp, stage-4 budget.
// Out: F redistributed; the border points; the stage-4 ("blue") points. Invariants: Σ F is
// unchanged (to round-off); λ = 1 leaves F untouched; at most budget points receive in stage 4;
// deterministic order.
#pragma once
#include "sim/mesh/mesh.hpp"

namespace sim {

// Generation-stamped marks: O(1) reset, so a step costs O(contact region), not O(body).
class Marks {
 public:
  void reset(size_t n) {
    if (s_.size() < n) s_.resize(n, 0);
    if (++gen_ == 0) {
      std::fill(s_.begin(), s_.end(), 0u);
      gen_ = 1;
    }
  }
  bool get(int i) const { return s_[i] == gen_; }
  void set(int i) { s_[i] = gen_; }

 private:
  std::vector<uint32_t> s_;
  uint32_t gen_ = 0;
};

struct RedistScratch {
  Marks colliding, mark;
  std::vector<int> queue, next, kids, members, starts;
  std::vector<double> w, ramp;
};

// Colliding points with at least one non-colliding neighbour (ascending).
void border_points(const Adjacency& adj, const std::vector<int>& colliding, RedistScratch& s, std::vector<int>& border);

// Stage 3. One breadth-first pass per connected region of colliding points, rooted at its
// deepest point (lowest index on ties). roots: the roots used, one per region. ramp_depth (m):
// a kid at depth d weighs ω·s with s = min(1, d / ramp_depth), and a point passes on
// (1−λ)·max s of its force, so a point joining or leaving the colliding set at depth 0 changes
// no force (sim/METHOD.md, Listing 1, 7.); 0 = off, eq. (3)–(4) as printed.
struct Stage3Inputs {
  const MatX3& X;                     // #V×3 positions
  const Adjacency& adj;               // edge adjacency
  const std::vector<int>& colliding;  // ascending
  const std::vector<double>& depth;   // per colliding point, m
  double lambda;                      // attenuation λ, [0, 1]
  double ell;                         // the body's mean edge, m
  double ramp_depth = 0;              // m; 0 = off
};
void stage3(const Stage3Inputs& in, MatX3& F, RedistScratch& s, std::vector<int>& roots);

// Stage 4. Breadth-first from the border points into non-colliding points; at most `budget`
// non-colliding points receive force (budget = max(0, ⌊μN − N_c⌋)). reached: the receivers in
// the order reached.
struct Stage4Inputs {
  const MatX3& X;
  const Adjacency& adj;
  const std::vector<int>& colliding;  // ascending
  const std::vector<int>& border;     // ascending
  double lambda;
  long long budget;
  double ell;  // m
};
void stage4(const Stage4Inputs& in, MatX3& F, RedistScratch& s, std::vector<int>& reached);

// The moment correction (ResponseParams::torque_correction). Adds ΔF_i = b × (x_i − c) over the
// points of `a` and `b_pts` (c their centroid): Σ ΔF = 0, and b minimises Σ|ΔF|² subject to
// Σ x_i × F_i = moment afterwards. A set whose points are (nearly) collinear cannot carry a moment
// about their line: that component is left (eigenvalues below 1e-12 of the trace are dropped).
// Returns |ΔM| left uncorrected (N·m; 0 up to round-off on a set spanning a plane).
double restore_moment(const MatX3& X, const std::vector<int>& a, const std::vector<int>& b_pts, const Vec3& moment,
                      MatX3& F);

inline long long stage4_budget(double mu, int n_points, int n_colliding) {
  double b = std::floor(mu * n_points - n_colliding);
  return b > 0 ? static_cast<long long>(b) : 0;
}

}  // namespace sim
