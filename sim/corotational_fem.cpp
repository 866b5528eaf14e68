// Co-rotational linear FEM (Müller & Gross 2004 warped stiffness), implicit Euler, PCG.
// Per tet: R from F = Ds·Dm⁻¹ by a warm-started Newton iteration on the polar rotation with
// Müller et al. 2016's robust step as its fallback (sim/rotation.hpp; survives inverted tets; four
// tets at a time where the CPU has AVX2, bitwise the scalar result);
// force f_a = −V·R·σ(sym(RᵀF) − I)·g_a; stiffness blocks
// K_ab = V(λ ĝ_a ĝ_bᵀ + μ(ĝ_a·ĝ_b)I + μ ĝ_b ĝ_aᵀ), ĝ = R g (rest shape-function gradients).
// Step: (M(1 + hα) + (hβ + h²)K) v⁺ = M v + h (f_e(x) + f_ext + M g), x⁺ = x + h v⁺, by CG
// preconditioned with SSOR (Eisenstat's trick) or block Jacobi (solver.preconditioner). The linear
// system is held in the sweep order: vertices by colour, so no two rows of a colour couple.
// Threads (solver.threads): the per-tet rotations and stresses, the per-row gathers of forces and
// stiffness blocks, the matrix-vector products, the preconditioners and the SSOR sweeps (colour by
// colour) run in parallel, each item writing only its own output; every sum is taken in one fixed
// order (per-row parts, added by position), so any thread count is bitwise identical. Where the
// CPU has AVX2 the sweeps' and products' 3×3 blocks are multiplied a column to a register
// (AvxBlocks), bitwise the scalar code.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numeric>

#include "deformable.hpp"
#include "parallel.hpp"
#include "rotation.hpp"
#include "simd.hpp"
#include "xpbd.hpp"

namespace sim {
namespace {

// A·x for a 3×3 block, inline, entry by entry in the order Eigen 3.4's (out-of-line) 3×3 product
// takes — rows 0 and 1 (p0 + p1) + p2, row 2 p0 + (p1 + p2) — so the state stays bitwise what it
// was with Eigen's call (the pinned hash), without the call: a turned tet's four rotated
// gradients (and, until the CG update took the block product, its Dρ) were ~31k calls a fig6 step
// (1.7 % of its instructions).
SIM_INLINE Vec3 mul3(const Mat3& A, const Vec3& x) {
  return Vec3((A(0, 0) * x[0] + A(0, 1) * x[1]) + A(0, 2) * x[2], (A(1, 0) * x[0] + A(1, 1) * x[1]) + A(1, 2) * x[2],
              A(2, 0) * x[0] + (A(2, 1) * x[1] + A(2, 2) * x[2]));
}

// The solve's 3×3 block products (a block column-major, as Mat3 stores it; vectors as 3 doubles):
// t = B·x entry by entry as (B(i,0)·x0 + B(i,1)·x1) + B(i,2)·x2, then acc + t or acc − t. Scalar
// code (three entries) and AVX2 code (rows 0–2 in the lanes 0–2 of one register, lane 3 zero) do
// exactly these operations per entry, so both give bitwise the same result (sim/simd.hpp's
// contract; this file is built with -ffp-contract=off).
struct ScalarBlocks {
  using V = std::array<double, 3>;
  static SIM_INLINE V load(const double* p) { return {p[0], p[1], p[2]}; }
  static SIM_INLINE V zero() { return {0.0, 0.0, 0.0}; }
  static SIM_INLINE void store(const V& a, double* p) { p[0] = a[0], p[1] = a[1], p[2] = a[2]; }
  static SIM_INLINE V mul(const Mat3& B, const double* x) {
    const double* b = B.data();
    V t;
    for (int i = 0; i < 3; ++i) t[i] = (b[i] * x[0] + b[3 + i] * x[1]) + b[6 + i] * x[2];
    return t;
  }
  static SIM_INLINE void add(V& a, const V& t) { a[0] += t[0], a[1] += t[1], a[2] += t[2]; }
  static SIM_INLINE void sub(V& a, const V& t) { a[0] -= t[0], a[1] -= t[1], a[2] -= t[2]; }
  // The assembly's block updates (a tet corner pair's R·K·Rᵀ block, scaled): per entry (k, c),
  // B(k, c) += e + (k == c ? d : nothing), e = la_k gb_c + gb_k ma_c (add_block) or
  // (la_k gb_c − lo_k ob_c) + (gb_k ma_c − ob_k mo_c) (update_block: new minus old in one pass).
  template <class E>
  static SIM_INLINE void add_entries(Mat3& B, E&& e, double d) {
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) {
        double v = e(k, c);
        if (k == c) v += d;
        B(k, c) += v;
      }
  }
  static SIM_INLINE void add_block(Mat3& B, const Vec3& la, const Vec3& ma, const Vec3& gb, double d) {
    add_entries(B, [&](int k, int c) { return la[k] * gb[c] + gb[k] * ma[c]; }, d);
  }
  static SIM_INLINE void update_block(Mat3& B, const Vec3& la, const Vec3& ma, const Vec3& lo, const Vec3& mo,
                                      const Vec3& gb, const Vec3& ob, double d) {
    add_entries(B, [&](int k, int c) { return (la[k] * gb[c] - lo[k] * ob[c]) + (gb[k] * ma[c] - ob[k] * mo[c]); }, d);
  }
};
struct AvxBlocks {
  using V = simd::d4;
  static SIM_INLINE V load(const double* p) { return V{p[0], p[1], p[2], 0.0}; }
  static SIM_INLINE V zero() { return V{}; }
  static SIM_INLINE void store(const V& a, double* p) { std::memcpy(p, &a, 3 * sizeof(double)); }
  static SIM_INLINE V mul(const Mat3& B, const double* x) {
    // Columns 0 and 1 as 32-byte loads, column 2 from entries 5–8 moved down one lane (no read
    // past the block); lane 3 of the columns is zeroed, so the extra lane stays 0 whatever x.
    const double* b = B.data();
    V c0, c1, t;
    std::memcpy(&c0, b, sizeof(V));
    std::memcpy(&c1, b + 3, sizeof(V));
    std::memcpy(&t, b + 5, sizeof(V));
    const simd::m4 keep = {-1, -1, -1, 0};
    c0 = (V)((simd::m4)c0 & keep);
    c1 = (V)((simd::m4)c1 & keep);
    const V c2 = (V)((simd::m4)__builtin_shufflevector(t, t, 1, 2, 3, 3) & keep);
    return (c0 * x[0] + c1 * x[1]) + c2 * x[2];
  }
  static SIM_INLINE void add(V& a, const V& t) { a += t; }
  static SIM_INLINE void sub(V& a, const V& t) { a -= t; }
  // The block's nine entries, column-major, as two lane vectors (entries 0–3: (k, c) = (0,0),
  // (1,0), (2,0), (0,1); 4–7: (1,1), (2,1), (0,2), (1,2)) and entry 8 = (2,2) alone; the diagonal
  // ones are lane 0 of each vector and entry 8. The same per-entry operations as ScalarBlocks.
  static SIM_INLINE V k0(const Vec3& a) { return V{a[0], a[1], a[2], a[0]}; }
  static SIM_INLINE V c0(const Vec3& a) { return V{a[0], a[0], a[0], a[1]}; }
  static SIM_INLINE V k1(const Vec3& a) { return V{a[1], a[2], a[0], a[1]}; }
  static SIM_INLINE V c1(const Vec3& a) { return V{a[1], a[1], a[2], a[2]}; }
  static SIM_INLINE void add_entries(Mat3& B, V e0, V e1, double e8, double d) {
    const simd::m4 lane0 = {-1, 0, 0, 0};
    e0 = lane0 ? e0 + d : e0;
    e1 = lane0 ? e1 + d : e1;
    double* b = B.data();
    V b0, b1;
    std::memcpy(&b0, b, sizeof(V));
    std::memcpy(&b1, b + 4, sizeof(V));
    b0 += e0, b1 += e1;
    std::memcpy(b, &b0, sizeof(V));
    std::memcpy(b + 4, &b1, sizeof(V));
    b[8] += e8 + d;
  }
  static SIM_INLINE void add_block(Mat3& B, const Vec3& la, const Vec3& ma, const Vec3& gb, double d) {
    add_entries(B, k0(la) * c0(gb) + k0(gb) * c0(ma), k1(la) * c1(gb) + k1(gb) * c1(ma), la[2] * gb[2] + gb[2] * ma[2], d);
  }
  static SIM_INLINE void update_block(Mat3& B, const Vec3& la, const Vec3& ma, const Vec3& lo, const Vec3& mo,
                                      const Vec3& gb, const Vec3& ob, double d) {
    add_entries(B, (k0(la) * c0(gb) - k0(lo) * c0(ob)) + (k0(gb) * c0(ma) - k0(ob) * c0(mo)),
                (k1(la) * c1(gb) - k1(lo) * c1(ob)) + (k1(gb) * c1(ma) - k1(ob) * c1(mo)),
                (la[2] * gb[2] - lo[2] * ob[2]) + (gb[2] * ma[2] - ob[2] * mo[2]), d);
  }
};

class CorotationalFEM final : public DeformableModel {
 public:
  CorotationalFEM(const TetMesh& rest, const RestData& rd, const Material& mat, const SolverOptions& opt)
      : T_(rest.T), X0_(rest.V), rd_(rd), mu_(mat.lame_mu()), lambda_(mat.lame_lambda()),
        alpha_(mat.rayleigh_alpha), beta_(mat.rayleigh_beta), opt_(opt) {
    const int nv = static_cast<int>(X0_.rows()), nt = static_cast<int>(T_.rows());
    q_.assign(nt, Eigen::Quaterniond::Identity());
    grads_.resize(nt);
    for (int t = 0; t < nt; ++t) {
      const Mat3& Di = rd_.Dm_inv[t];
      for (int a = 1; a < 4; ++a) grads_[t][a] = Di.row(a - 1).transpose();
      grads_[t][0] = -(grads_[t][1] + grads_[t][2] + grads_[t][3]);
    }
    // The sweep order: a greedy colouring of the edge graph (the lowest colour no earlier
    // neighbour has, in index order), vertices by colour, index ascending within a colour. order_[r]
    // is the vertex at position r, rank_[i] the position of vertex i.
    {
      std::vector<int> colour(nv, -1);
      std::vector<char> used;
      for (int i = 0; i < nv; ++i) {
        const auto& nb = rd_.adj.of(i);
        used.assign(nb.size() + 1, 0);
        for (int j : nb)
          if (colour[j] >= 0 && colour[j] < static_cast<int>(used.size())) used[colour[j]] = 1;
        int c = 0;
        while (used[c]) ++c;
        colour[i] = c;
      }
      order_.resize(nv);
      std::iota(order_.begin(), order_.end(), 0);
      std::stable_sort(order_.begin(), order_.end(), [&](int a, int b) { return colour[a] < colour[b]; });
      rank_.resize(nv);
      for (int r = 0; r < nv; ++r) rank_[order_[r]] = r;
      // Each colour's positions [colour_start_[c], colour_start_[c + 1]).
      colour_start_.assign(1, 0);
      for (int r = 0; r < nv; ++r)
        if (r > 0 && colour[order_[r]] != colour[order_[r - 1]]) colour_start_.push_back(r);
      colour_start_.push_back(nv);
    }
    // Block-CSR pattern over positions: row r holds r and its edge neighbours' positions, ascending
    // (those before diag_[r] are L, after it U, for the sweeps).
    row_.assign(nv + 1, 0);
    for (int r = 0; r < nv; ++r) row_[r + 1] = row_[r] + 1 + static_cast<int>(rd_.adj.of(order_[r]).size());
    col_.resize(row_[nv]);
    diag_.resize(nv);
    for (int r = 0; r < nv; ++r) {
      int k = row_[r];
      col_[k++] = r;
      for (int j : rd_.adj.of(order_[r])) col_[k++] = rank_[j];
      std::sort(col_.begin() + row_[r], col_.begin() + row_[r + 1]);
      diag_[r] = static_cast<int>(std::find(col_.begin() + row_[r], col_.begin() + row_[r + 1], r) - col_.begin());
    }
    // Per (tet, corner a), by tet: the slots of blocks (a, b), and which b sit on or above a's row
    // position (reordered by incidence below).
    std::vector<int> slot_t(static_cast<size_t>(nt) * 16);
    std::vector<unsigned char> upper_t(static_cast<size_t>(nt) * 4, 0);
    for (int t = 0; t < nt; ++t)
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) {
          const int r = rank_[T_(t, a)], c = rank_[T_(t, b)];
          int k = row_[r];
          while (col_[k] != c) ++k;
          slot_t[static_cast<size_t>(t) * 16 + a * 4 + b] = k;
          if (c >= r) upper_t[static_cast<size_t>(t) * 4 + a] |= static_cast<unsigned char>(1u << b);
        }
    // mirror_[k]: the slot of block (c, r) for the block k = (r, c).
    mirror_.resize(col_.size());
    for (int r = 0; r < nv; ++r)
      for (int k = row_[r]; k < row_[r + 1]; ++k) {
        const int c = col_[k];
        int m = row_[c];
        while (col_[m] != r) ++m;
        mirror_[k] = m;
      }
    // Incidence: the (tet, corner) pairs at each vertex, tets ascending.
    inc_row_.assign(nv + 1, 0);
    for (int t = 0; t < nt; ++t)
      for (int a = 0; a < 4; ++a) ++inc_row_[T_(t, a) + 1];
    for (int i = 0; i < nv; ++i) inc_row_[i + 1] += inc_row_[i];
    inc_.resize(static_cast<size_t>(nt) * 4);
    {
      std::vector<int> fill(inc_row_.begin(), inc_row_.end() - 1);
      for (int t = 0; t < nt; ++t)
        for (int a = 0; a < 4; ++a) inc_[fill[T_(t, a)]++] = t * 4 + a;
    }
    // The slots and upper masks in incidence order, so the per-vertex assembly streams through
    // them (by tet, each row's ~17 tets meant ~17 scattered cache lines: the profile's hottest loads).
    slot_.resize(static_cast<size_t>(nt) * 16);
    upper_.resize(static_cast<size_t>(nt) * 4);
    for (size_t m = 0; m < inc_.size(); ++m) {
      const size_t ta = static_cast<size_t>(inc_[m]);  // t * 4 + a
      upper_[m] = upper_t[ta];
      for (int b = 0; b < 4; ++b) slot_[m * 4 + b] = slot_t[ta * 4 + b];
    }
    A_.resize(col_.size());
    q_built_.assign(nt, Eigen::Quaterniond::Identity());
    stale_.assign(nt, 1);
    row_stale_.assign(nv, 1);
    PV_.resize(nt);
    G_.resize(nt);
    G_old_.resize(nt);
    if (opt_.threads > 1) pool_ = std::make_unique<ThreadPool>(opt_.threads);
  }

  const char* name() const override { return "corotational"; }

  void elastic_forces(const MatX3& x, MatX3& f) const override {
    const int nt = static_cast<int>(T_.rows());
    std::vector<Mat3> PV;
    converged_rotations(x, PV);
    f.setZero(x.rows(), 3);
    for (int t = 0; t < nt; ++t)
      for (int a = 0; a < 4; ++a) f.row(T_(t, a)) -= (PV[t] * grads_[t][a]).transpose();
  }

  double elastic_energy(const MatX3& x) const override {
    const int nt = static_cast<int>(T_.rows());
    std::vector<Mat3> R, PV;
    converged_rotations(x, PV, &R);
    double e = 0;
    for (int t = 0; t < nt; ++t) {
      const Mat3 eps = strain(deformation_gradient(x, t), R[t]);
      e += rd_.volume[t] * (mu_ * eps.squaredNorm() + 0.5 * lambda_ * eps.trace() * eps.trace());
    }
    return e;
  }

  StepStats step(BodyState& s, const StepInputs& in) override {
    const int nv = static_cast<int>(s.x.rows()), nt = static_cast<int>(T_.rows());
    const double h = in.dt;
    const double cK = h * beta_ + h * h;
    own_threads_ = in.own_threads;
    const Clock::time_point t_rotate = Clock::now();
    // Per tet, independent: deformation gradient, warm-started rotation, the stress times the
    // volume (PV = V·R·σ) and the rotated, scaled shape-function gradients.
    // A tet's stiffness is rebuilt (G_ from the current R) when its rotation has turned more than
    // stiffness_reuse since the last build, or Δt changed; |vec(q_a⁻¹q)| = sin(angle / 2).
    const bool rebuild_all = h != h_built_ || opt_.stiffness_reuse <= 0;
    h_built_ = h;
    const double half_sin = std::sin(0.5 * opt_.stiffness_reuse);
    // R is formed for the turned tets only (rotation_matrix: bitwise the kernel's R).
    const TetKernel tk = kernel(s.x, opt_.rotation_iterations, opt_.rotation_tolerance);
    par(nt, [&](int t0, int t1) {
      corotate_tets(tk, t0, t1, q_.data(), nullptr, PV_.data(), opt_.simd);
      for (int t = t0; t < t1; ++t) {
        const bool turned = rebuild_all || (q_built_[t].conjugate() * q_[t]).vec().norm() > half_sin;
        stale_[t] = turned;
        if (!turned) continue;
        q_built_[t] = q_[t];
        if (!rebuild_all) G_old_[t] = G_[t];
        const Mat3 R = rotation_matrix(q_[t]);
        for (int a = 0; a < 4; ++a) G_[t][a] = mul3(R, grads_[t][a]);
      }
    }, 512);
    const Clock::time_point t_assemble = Clock::now();
    // Per vertex, independent (a gather over the tets at vertex i, in ascending tet order, in
    // vertex order for the tets' locality): the elastic force f_i = −Σ V·P·g_a and the stiffness
    // blocks of i's row, r = rank_[i]. No row is written by two items, so any thread count sums in
    // the same order.
    fe_.resize(nv, 3);
    // Only the blocks on and above the diagonal (positions c ≥ r) are summed; the ones below are
    // copied as transposes in a second pass (K_cr = K_rcᵀ), so A is exactly symmetric and 6 of each
    // tet's 16 block products are saved.
    // A row is summed afresh when everything is rebuilt or at least half its tets turned;
    // otherwise it changes by its turned tets only, each adding its blocks at the new rotation and
    // taking off those at the rotation they were built with (G_old_). A row with no turned tet
    // keeps its blocks (and its preconditioner block).
    const bool avx = use_avx();
    par(nv, [&](int i0, int i1) {
      if (avx) assemble_rows_avx(i0, i1, h, cK, rebuild_all);
      else assemble_rows<ScalarBlocks>(i0, i1, h, cK, rebuild_all);
    }, 256);
    // The blocks below the diagonal, as transposes, from the rows that rebuilt theirs.
    par(nv, [&](int r0, int r1) {
      for (int r = r0; r < r1; ++r)
        for (int k = row_[r]; k < diag_[r]; ++k)
          if (row_stale_[col_[k]]) A_[k] = A_[mirror_[k]].transpose();
    }, 256);
    const Clock::time_point t_solve = Clock::now();
    rhs_.resize(nv, 3);
    const auto& M = rd_.mass;
    // The residual's scale: the gross size of the terms b is made of, ‖Mv‖ + h(‖f_e‖ + ‖f_ext‖ +
    // ‖Mg‖) over the free vertices. Not ‖b‖ itself: at rest or in resting contact the terms cancel,
    // b → 0, and ‖r‖ ≤ tol·‖b‖ asks for ever more digits of a vanishing number (fig4 ran every
    // step into the iteration cap that way).
    double mv2 = 0, fe2 = 0, fx2 = 0, mg2 = 0;
    for (int i = 0; i < nv; ++i) {
      Eigen::RowVector3d f = fe_.row(i);
      if (in.f_ext) f += in.f_ext->row(i);
      if (in.gravity_on) f += M[i] * in.gravity.transpose();
      rhs_.row(rank_[i]) = M[i] * s.v.row(i) + h * f;
      if (in.fixed && (*in.fixed)[i]) continue;
      mv2 += M[i] * M[i] * s.v.row(i).squaredNorm();
      fe2 += fe_.row(i).squaredNorm();
      if (in.f_ext) fx2 += in.f_ext->row(i).squaredNorm();
      if (in.gravity_on) mg2 += M[i] * M[i];
    }
    const double scale = std::sqrt(mv2) + h * (std::sqrt(fe2) + std::sqrt(fx2) + std::sqrt(mg2) * in.gravity.norm());
    StepStats st = solve(s.v, in, scale);
    // x⁺ = x + h·v⁺, so the step's largest displacement is h·max|v⁺| (to round-off).
    double v2 = 0;
    for (int i = 0; i < nv; ++i) {
      v2 = std::max(v2, s.v.row(i).squaredNorm());
      s.x.row(i) += h * s.v.row(i);
    }
    if (!s.x.allFinite()) throw NumericalError("corotational FEM: non-finite positions after the step");
    st.max_speed = std::sqrt(v2);
    st.max_displacement = h * st.max_speed;
    st.ms = {ms_between(t_rotate, t_assemble), ms_between(t_assemble, t_solve), ms_between(t_solve)};
    return st;
  }

 private:
  TetKernel kernel(const MatX3& x, int max_iter, double tol) const {
    return TetKernel{x, T_, rd_.Dm_inv, rd_.volume, mu_, lambda_, max_iter, tol};
  }
  // Every tet's V·P (and R, if asked) at x from a cold start, converged to 1e-12 rad (forces and
  // energy).
  void converged_rotations(const MatX3& x, std::vector<Mat3>& PV, std::vector<Mat3>* R = nullptr) const {
    const int nt = static_cast<int>(T_.rows());
    std::vector<Eigen::Quaterniond> q(nt, Eigen::Quaterniond::Identity());
    PV.resize(nt);
    if (R) R->resize(nt);
    corotate_tets(kernel(x, 100, 1e-12), 0, nt, q.data(), R ? R->data() : nullptr, PV.data());
  }
  // Fixed rows (by position) of a solve vector to zero.
  void zero_fixed_rows(MatX3& w) const {
    for (int r = 0; r < static_cast<int>(w.rows()); ++r)
      if (fixed_p_[r]) w.row(r).setZero();
  }
  Mat3 deformation_gradient(const MatX3& x, int t) const {
    Vec3 x0 = row3(x, T_(t, 0));
    Mat3 Ds;
    for (int k = 0; k < 3; ++k) Ds.col(k) = row3(x, T_(t, k + 1)) - x0;
    return Ds * rd_.Dm_inv[t];
  }
  // The co-rotated linear strain ε = sym(RᵀF) − I.
  static Mat3 strain(const Mat3& F, const Mat3& R) {
    const Mat3 S = R.transpose() * F;
    return 0.5 * (S + S.transpose()) - Mat3::Identity();
  }
  template <class F>
  void par(int n, F&& f, int min_items = 256) {
    if (pool_ && own_threads_) pool_->run(n, f, min_items);
    else f(0, n);
  }
  void matvec(const MatX3& p, MatX3& out) {
    out.resize(p.rows(), 3);
    const bool avx = use_avx();
    par(static_cast<int>(p.rows()), [&](int i0, int i1) {
      if (avx) matvec_avx(p.data(), out.data(), i0, i1);
      else matvec_rows<ScalarBlocks>(p.data(), out.data(), i0, i1);
    });
  }
  bool use_avx() const { return opt_.simd && simd_available(); }
  // The per-vertex gather of step() over vertices [i0, i1): elastic forces and stiffness rows.
  // B: the block entries' code (ScalarBlocks / AvxBlocks, bitwise the same).
  template <class B>
  SIM_INLINE void assemble_rows(int i0, int i1, double h, double cK, bool rebuild_all) {
    const auto& M = rd_.mass;
    for (int i = i0; i < i1; ++i) {
      const int r = rank_[i];
      int turned = 0;
      for (int m = inc_row_[i]; m < inc_row_[i + 1]; ++m) turned += stale_[inc_[m] >> 2];
      row_stale_[r] = turned > 0;
      // Afresh when at least half the row's tets turned (the update would cost as much).
      const bool afresh = rebuild_all || (turned > 0 && !opt_.stiffness_incremental) ||
                          2 * turned >= inc_row_[i + 1] - inc_row_[i];
      if (afresh)
        for (int k = diag_[r]; k < row_[r + 1]; ++k) A_[k].setZero();
      Vec3 f = Vec3::Zero();
      for (int m = inc_row_[i]; m < inc_row_[i + 1]; ++m) {
        const int t = inc_[m] >> 2, a = inc_[m] & 3;
        f.noalias() -= PV_[t] * grads_[t][a];
        if (!afresh && !stale_[t]) continue;
        // Tet t's blocks (a, b) for the b on or after a's row position (upper_), with its rotated
        // gradients: added (afresh), or changed from the gradients they were built with (G_old_).
        const double V = rd_.volume[t] * cK;
        const std::array<Vec3, 4>& g = G_[t];
        const Vec3 lga = (V * lambda_) * g[a], mga = (V * mu_) * g[a];
        const size_t base = static_cast<size_t>(m) * 4;
        const unsigned up = upper_[m];
        if (afresh) {
          for (int b = 0; b < 4; ++b)
            if (up >> b & 1u) B::add_block(A_[slot_[base + b]], lga, mga, g[b], mga.dot(g[b]));
        } else {
          const std::array<Vec3, 4>& o = G_old_[t];
          const Vec3 loa = (V * lambda_) * o[a], moa = (V * mu_) * o[a];
          for (int b = 0; b < 4; ++b)
            if (up >> b & 1u)
              B::update_block(A_[slot_[base + b]], lga, mga, loa, moa, g[b], o[b], mga.dot(g[b]) - moa.dot(o[b]));
        }
      }
      if (afresh) A_[diag_[r]].diagonal().array() += M[i] * (1.0 + h * alpha_);
      fe_.row(i) = f.transpose();
    }
  }
  SIM_AVX2_FN void assemble_rows_avx(int i0, int i1, double h, double cK, bool rebuild_all) {
    assemble_rows<AvxBlocks>(i0, i1, h, cK, rebuild_all);
  }
  template <class B>
  SIM_INLINE void matvec_rows(const double* p, double* out, int i0, int i1) const {
    for (int i = i0; i < i1; ++i) {
      typename B::V acc = B::zero();
      for (int k = row_[i]; k < row_[i + 1]; ++k) B::add(acc, B::mul(A_[k], p + 3 * col_[k]));
      B::store(acc, out + 3 * i);
    }
  }
  SIM_AVX2_FN void matvec_avx(const double* p, double* out, int i0, int i1) const {
    matvec_rows<AvxBlocks>(p, out, i0, i1);
  }
  void precondition(const MatX3& r, MatX3& z) {
    par(static_cast<int>(r.rows()), [&](int i0, int i1) {
      for (int i = i0; i < i1; ++i) z.row(i) = (Pinv_[i] * row3(r, i)).transpose();
    });
  }
  // The stopping test is ‖r‖ ≤ tol·scale', scale'² = max(scale², ‖r₀‖²): or the initial residual,
  // when it is larger — prescribed velocities of fixed (attached) vertices put a residual into a
  // body whose own terms are all zero (a resting tumour carried by its kidney); a warm start is then
  // asked for a 1/tol reduction, not for 1e-300.
  static double residual_scale2(double scale, double rr0) { return std::max({scale * scale, rr0, 1e-300}); }
  // v⁺ from the assembled A_ and rhs_ (by position), warm-started from v; fixed vertices take
  // their prescribed velocities.
  StepStats solve(MatX3& v, const StepInputs& in, double scale) {
    const int nv = static_cast<int>(v.rows());
    vp_.resize(nv, 3);
    fixed_p_.resize(nv);
    for (int r = 0; r < nv; ++r) {
      const int i = order_[r];
      fixed_p_[r] = in.fixed && (*in.fixed)[i];
      if (fixed_p_[r]) vp_.row(r) = in.v_fixed ? Eigen::RowVector3d(in.v_fixed->row(i)) : Eigen::RowVector3d::Zero();
      else vp_.row(r) = v.row(i);
    }
    Pinv_.resize(nv);
    par(nv, [&](int r0, int r1) {
      for (int r = r0; r < r1; ++r)
        if (row_stale_[r]) Pinv_[r] = A_[diag_[r]].inverse();
    });
    r_.resize(nv, 3);
    matvec(vp_, r_);
    r_ = rhs_ - r_;
    zero_fixed_rows(r_);
    double rr = r_.squaredNorm();
    const double scale2 = residual_scale2(scale, rr);
    // The warm start v moved within the span of the velocity's last K changes (d_0 = v − v_1,
    // d_j = v_j − v_(j+1), v_j the warm start j steps ago) to the point of least energy error
    // ½eᵀAe there — never a worse start than v in the A-norm: each d_j A-orthogonalised against
    // the ones before, then one exact line search along it. K matrix-vector products a step,
    // none when v already meets the tolerance; the stopping test keeps v's own scale'.
    const int K = opt_.warm_start_history;
    int k = 0;  // directions available (a history of the same size)
    while (k < static_cast<int>(hist_.size()) && hist_[k].rows() == nv) ++k;
    const bool extrapolate = k > 0 && rr > opt_.cg_tolerance * opt_.cg_tolerance * scale2;
    dir_.resize(k);
    adir_.resize(k);
    if (extrapolate)
      for (int j = 0; j < k; ++j) {
        const MatX3& newer = j == 0 ? vp_ : hist_[j - 1];
        dir_[j].resize(nv, 3);
        for (int r = 0; r < nv; ++r)
          if (fixed_p_[r]) dir_[j].row(r).setZero();
          else dir_[j].row(r) = newer.row(r) - hist_[j].row(r);
      }
    if (K > 0) {  // this step's warm start joins the history
      hist_.resize(K);
      std::rotate(hist_.rbegin(), hist_.rbegin() + 1, hist_.rend());
      hist_[0] = vp_;
    }
    if (extrapolate) {
      int kept = 0;
      std::vector<double> eAe(k);
      for (int j = 0; j < k; ++j) {
        MatX3 &e = dir_[j], &ae = adir_[j];
        ae.resize(nv, 3);
        matvec(e, ae);
        zero_fixed_rows(ae);
        const double n0 = (e.array() * ae.array()).sum();
        for (int i = 0; i < kept; ++i) {
          const double c = (e.array() * adir_[i].array()).sum() / eAe[i];
          e -= c * dir_[i];
          ae -= c * adir_[i];
        }
        const double n1 = (e.array() * ae.array()).sum();
        if (!(n1 > 1e-10 * n0)) continue;  // (nearly) in the span already, or no change at all
        const double w = (e.array() * r_.array()).sum() / n1;
        vp_ += w * e;
        r_ -= w * ae;
        if (kept != j) std::swap(dir_[kept], e), std::swap(adir_[kept], ae);
        eAe[kept++] = n1;
      }
      rr = r_.squaredNorm();
    }
    const StepStats st = opt_.preconditioner == Preconditioner::Ssor ? cg_ssor(rr, scale2) : cg_jacobi(rr, scale2);
    if (in.fixed_load) {
      if (!in.fixed) throw std::invalid_argument("fixed_load: expected fixed flags");
      fixed_loads(*in.fixed, in.dt, *in.fixed_load);
    }
    for (int r = 0; r < nv; ++r) v.row(order_[r]) = vp_.row(r);
    if (!v.allFinite()) throw NumericalError("corotational FEM: the linear solve produced non-finite velocities");
    return st;
  }
  // StepInputs::fixed_load, by vertex, after the solve: at a fixed vertex i, the elastic force of
  // the implicit step, f_e − h·K v⁺ (K as the system holds it, with the tets' lagged gradients G_),
  // over i's tets that have a free vertex — a tet whose four vertices are all fixed moves as they
  // are prescribed, so its stress is the prescriber's business. The stiffness damping (β) is left
  // out. Zero rows elsewhere.
  void fixed_loads(const std::vector<uint8_t>& fixed, double h, MatX3& out) const {
    const int nv = static_cast<int>(fixed.size());
    out.setZero(nv, 3);
    for (int i = 0; i < nv; ++i) {
      if (!fixed[i]) continue;
      Vec3 f = Vec3::Zero();
      for (int m = inc_row_[i]; m < inc_row_[i + 1]; ++m) {
        const int t = inc_[m] >> 2, a = inc_[m] & 3;
        if (fixed[T_(t, 0)] && fixed[T_(t, 1)] && fixed[T_(t, 2)] && fixed[T_(t, 3)]) continue;
        f.noalias() -= PV_[t] * grads_[t][a];
        // (K_t v)_a = V Σ_b λ ĝ_a (ĝ_b·v_b) + μ ĝ_b (ĝ_a·v_b) + μ (ĝ_a·ĝ_b) v_b
        const std::array<Vec3, 4>& g = G_[t];
        Vec3 kv = Vec3::Zero();
        for (int b = 0; b < 4; ++b) {
          const Vec3 vb = row3(vp_, rank_[T_(t, b)]);
          kv += lambda_ * g[b].dot(vb) * g[a] + mu_ * g[a].dot(vb) * g[b] + mu_ * g[a].dot(g[b]) * vb;
        }
        f -= (h * rd_.volume[t]) * kv;
      }
      out.row(i) = f.transpose();
    }
  }
  // Block-Jacobi PCG on vp_ from the residual r_ (‖r_‖² = rr); returns the iterations and ‖r‖ / scale'.
  StepStats cg_jacobi(double rr, double scale2) {
    const int nv = static_cast<int>(vp_.rows());
    z_.resize(nv, 3); p_.resize(nv, 3); q_v_.resize(nv, 3);
    precondition(r_, z_);
    p_ = z_;
    double rz = (r_.array() * z_.array()).sum();
    const double tol2 = opt_.cg_tolerance * opt_.cg_tolerance * scale2;
    StepStats st;
    while (st.iterations < opt_.cg_max_iterations && rr > tol2) {
      matvec(p_, q_v_);
      zero_fixed_rows(q_v_);
      double pq = (p_.array() * q_v_.array()).sum();
      if (!(pq > 0)) break;  // not positive definite along p (cannot happen for SPD A): stop
      double a = rz / pq;
      vp_ += a * p_;
      r_ -= a * q_v_;
      precondition(r_, z_);
      double rz2 = (r_.array() * z_.array()).sum();
      p_ = z_ + (rz2 / rz) * p_;
      rz = rz2;
      rr = r_.squaredNorm();
      ++st.iterations;
    }
    st.residual = std::sqrt(rr / scale2);
    return st;
  }
  // SSOR-preconditioned CG with Eisenstat's trick, on vp_ from the residual r_ (‖r_‖² = rr).
  // A = L + D + U by 3×3 blocks in the sweep order (U = Lᵀ), M = (D + L) D⁻¹ (D + U). CG on the
  // split system Â = E⁻¹ A E⁻ᵀ, E = (D + L) D^(-1/2), written in s = D^(1/2) p̂ and ρ = (D + L)⁻¹ r so
  // that no square root is formed: the search direction in v-space is p̃ = (D + U)⁻¹ s, and
  // Â p̂ ↔ w = p̃ + (D + L)⁻¹ (U p̃), since A p̃ = (D + L) p̃ + (D + U) p̃ − D p̃. Per iteration one
  // backward sweep (the blocks after the diagonal) and one forward sweep (before it, each block
  // used twice: for (D + L)⁻¹ and for L p̃, which keeps the true residual's recurrence r −= α A p̃,
  // A p̃ = L p̃ + s): one pass over A, as a matrix-vector product. Fixed rows are zero in every
  // vector, so their columns add nothing. With threads the sweeps and the update run side by side
  // (sweep(); every sum in position order), so the same result for any thread count.
  StepStats cg_ssor(double rr, double scale2) {
    const int nv = static_cast<int>(vp_.rows());
    for (MatX3* w : {&rho_, &drho_, &s_, &p_, &t_, &y_, &q_v_}) w->setZero(nv, 3);
    // ρ = (D + L)⁻¹ r, Dρ, γ = ρᵀDρ (= rᵀ M⁻¹ r).
    double gamma = sweep(Sweep::Start);
    double beta = 0;
    const double tol2 = opt_.cg_tolerance * opt_.cg_tolerance * scale2;
    const bool avx = use_avx();
    const std::vector<int> all_rows = {0, nv};  // the update's one range: its rows never couple
    StepStats st;
    while (st.iterations < opt_.cg_max_iterations && rr > tol2) {
      sweep(Sweep::Backward, beta);
      const double delta = sweep(Sweep::Forward);
      if (!(delta > 0)) break;  // not positive definite along p̃ (cannot happen for SPD A): stop
      const double alpha = gamma / delta;
      double gamma2 = 0;
      rr = 0;
      by_rows(kUpdateItems, all_rows, false, [&](int r0, int r1, double* red, double* red2, double* g, double* n) {
        if (avx) ssor_update_avx(r0, r1, alpha, red, red2, g, n);
        else ssor_update<ScalarBlocks>(r0, r1, alpha, red, red2, g, n);
      }, &gamma2, &rr);
      beta = gamma2 / gamma;
      gamma = gamma2;
      ++st.iterations;
    }
    st.residual = std::sqrt(rr / scale2);
    return st;
  }
  // The CG's row loops, through rows(r0, r1, red, red2, sum, sum2) over all positions [0, nv):
  // serially (red = red2 = nullptr; each row's parts go to *sum and *sum2 in position order), or —
  // with threads and enough rows — over the ranges [bounds[k], bounds[k + 1]) one after another
  // (k descending when `descending`), each range's rows side by side (they must not couple), each
  // row's parts to red_[r] and red2_[r], summed afterwards in ascending position order, which is
  // the serial loop's order: bitwise the same sums for any thread count. sum2 may be null.
  template <class Rows>
  void by_rows(int min_items, const std::vector<int>& bounds, bool descending, Rows&& rows, double* sum,
               double* sum2) {
    const int nv = bounds.back();
    if (!(pool_ && own_threads_ && nv >= 2 * min_items)) {
      rows(0, nv, nullptr, nullptr, sum, sum2);
      return;
    }
    red_.resize(nv);
    red2_.resize(nv);
    const int nb = static_cast<int>(bounds.size()) - 1;
    for (int k = 0; k < nb; ++k) {
      const int c = descending ? nb - 1 - k : k;
      const int c0 = bounds[c];
      par(bounds[c + 1] - c0, [&](int a, int b) { rows(c0 + a, c0 + b, red_.data(), red2_.data(), nullptr, nullptr); },
          min_items);
    }
    for (int r = 0; r < nv; ++r) {
      if (fixed_p_[r]) continue;
      if (sum) *sum += red_[r];
      if (sum2) *sum2 += red2_[r];
    }
  }
  // The sweeps run colour by colour (bounds = colour_start_): no two rows of a colour couple, so a
  // row reads only rows of colours already swept and writes only its own.
  enum class Sweep { Start, Backward, Forward };
  static constexpr int kSweepItems = 64, kUpdateItems = 256;  // rows per extra thread, at least
  // beta: the backward sweep's β (s = Dρ + βs); unused by the others.
  double sweep(Sweep which, double beta = 0) {
    const bool avx = use_avx();
    auto rows = [&](int r0, int r1, double* red, double*, double* sum, double*) {
      if (which == Sweep::Start) {
        if (avx) ssor_start_avx(r0, r1, red, sum);
        else ssor_start<ScalarBlocks>(r0, r1, red, sum);
      } else if (which == Sweep::Backward) {
        if (avx) ssor_backward_avx(r0, r1, beta);
        else ssor_backward<ScalarBlocks>(r0, r1, beta);
      } else {
        if (avx) ssor_forward_avx(r0, r1, red, sum);
        else ssor_forward<ScalarBlocks>(r0, r1, red, sum);
      }
    };
    double sum = 0;
    const bool backward = which == Sweep::Backward;  // colours in reverse, and no sum
    by_rows(kSweepItems, colour_start_, backward, rows, backward ? nullptr : &sum, nullptr);
    return sum;
  }
  // Each row's part of a sweep's sum goes to red[r] (side by side) or is added, in row order, to
  // the local acc (serial; the caller adds acc to *sum once, which starts at 0: the serial loop's
  // own sum).
  static SIM_INLINE void reduce(double v, int r, double* red, double& acc) {
    if (red) red[r] = v;
    else acc += v;
  }
  // cg_ssor's per-row update over [r0, r1): v += αp̃, ρ −= α(p̃ + y), Dρ, r −= α·Ap̃; the parts of
  // γ' = ρᵀDρ and ‖r‖² to red/red2 or to *gamma2/*rr (as reduce). Dρ by B's product, as the start
  // sweep forms it.
  template <class B>
  SIM_INLINE void ssor_update(int r0, int r1, double alpha, double* red, double* red2, double* gamma2,
                              double* rr) {
    using CMap = Eigen::Map<const Vec3>;
    using VMap = Eigen::Map<Vec3>;
    const Mat3* A = A_.data();
    double *V = vp_.data(), *R = r_.data(), *RHO = rho_.data(), *DRHO = drho_.data();
    const double *PT = p_.data(), *Y = y_.data(), *AP = q_v_.data();
    double g = 0, n = 0;
    for (int r = r0; r < r1; ++r) {
      if (fixed_p_[r]) continue;
      VMap(V + 3 * r) += alpha * CMap(PT + 3 * r);
      const Vec3 x = CMap(RHO + 3 * r) - alpha * (CMap(PT + 3 * r) + CMap(Y + 3 * r));
      VMap(RHO + 3 * r) = x;
      B::store(B::mul(A[diag_[r]], RHO + 3 * r), DRHO + 3 * r);
      reduce(x.dot(CMap(DRHO + 3 * r)), r, red, g);
      const Vec3 ri = CMap(R + 3 * r) - alpha * CMap(AP + 3 * r);
      VMap(R + 3 * r) = ri;
      reduce(ri.squaredNorm(), r, red2, n);
    }
    if (gamma2) *gamma2 += g;
    if (rr) *rr += n;
  }
  // The SSOR sweeps of cg_ssor over positions [r0, r1), on the vectors by position; B: the block
  // products' code. Start: ρ = (D + L)⁻¹ r, Dρ; the parts of γ = ρᵀDρ.
  template <class B>
  SIM_INLINE void ssor_start(int r0, int r1, double* red, double* sum) {
    using CMap = Eigen::Map<const Vec3>;
    const double *R = r_.data();
    double *RHO = rho_.data(), *DRHO = drho_.data();
    double g = 0;
    for (int r = r0; r < r1; ++r) {
      if (fixed_p_[r]) continue;
      typename B::V acc = B::load(R + 3 * r);
      for (int k = row_[r]; k < diag_[r]; ++k) B::sub(acc, B::mul(A_[k], RHO + 3 * col_[k]));
      double a[3];
      B::store(acc, a);
      B::store(B::mul(Pinv_[r], a), RHO + 3 * r);
      B::store(B::mul(A_[diag_[r]], RHO + 3 * r), DRHO + 3 * r);
      reduce(CMap(RHO + 3 * r).dot(CMap(DRHO + 3 * r)), r, red, g);
    }
    if (sum) *sum += g;
  }
  // Backward: s = Dρ + βs, t = U p̃, p̃ = D⁻¹ (s − t), positions descending within [r0, r1).
  template <class B>
  SIM_INLINE void ssor_backward(int r0, int r1, double beta) {
    using CMap = Eigen::Map<const Vec3>;
    using VMap = Eigen::Map<Vec3>;
    const double* DRHO = drho_.data();
    double *S = s_.data(), *PT = p_.data(), *T = t_.data();
    for (int r = r1 - 1; r >= r0; --r) {
      if (fixed_p_[r]) continue;
      const Vec3 si = CMap(DRHO + 3 * r) + beta * CMap(S + 3 * r);
      typename B::V acc = B::zero();
      for (int k = diag_[r] + 1; k < row_[r + 1]; ++k) B::add(acc, B::mul(A_[k], PT + 3 * col_[k]));
      B::store(acc, T + 3 * r);
      VMap(S + 3 * r) = si;
      const double d[3] = {si[0] - T[3 * r], si[1] - T[3 * r + 1], si[2] - T[3 * r + 2]};
      B::store(B::mul(Pinv_[r], d), PT + 3 * r);
    }
  }
  // Forward: y = (D + L)⁻¹ t, A p̃ = L p̃ + s, positions ascending; the parts of δ = sᵀ(p̃ + y) = p̃ᵀ A p̃.
  template <class B>
  SIM_INLINE void ssor_forward(int r0, int r1, double* red, double* sum) {
    using CMap = Eigen::Map<const Vec3>;
    const double *S = s_.data(), *PT = p_.data(), *T = t_.data();
    double *Y = y_.data(), *AP = q_v_.data();
    double d = 0;
    for (int r = r0; r < r1; ++r) {
      if (fixed_p_[r]) continue;
      typename B::V acc = B::load(T + 3 * r), lp = B::load(S + 3 * r);
      for (int k = row_[r]; k < diag_[r]; ++k) {
        B::sub(acc, B::mul(A_[k], Y + 3 * col_[k]));
        B::add(lp, B::mul(A_[k], PT + 3 * col_[k]));
      }
      double a[3];
      B::store(acc, a);
      B::store(lp, AP + 3 * r);
      B::store(B::mul(Pinv_[r], a), Y + 3 * r);
      reduce(CMap(S + 3 * r).dot(CMap(PT + 3 * r) + CMap(Y + 3 * r)), r, red, d);
    }
    if (sum) *sum += d;
  }
  SIM_AVX2_FN void ssor_update_avx(int r0, int r1, double alpha, double* red, double* red2, double* gamma2,
                                   double* rr) {
    ssor_update<AvxBlocks>(r0, r1, alpha, red, red2, gamma2, rr);
  }
  SIM_AVX2_FN void ssor_start_avx(int r0, int r1, double* red, double* sum) { ssor_start<AvxBlocks>(r0, r1, red, sum); }
  SIM_AVX2_FN void ssor_backward_avx(int r0, int r1, double beta) { ssor_backward<AvxBlocks>(r0, r1, beta); }
  SIM_AVX2_FN void ssor_forward_avx(int r0, int r1, double* red, double* sum) { ssor_forward<AvxBlocks>(r0, r1, red, sum); }

  MatX4i T_;
  MatX3 X0_;
  const RestData& rd_;
  double mu_, lambda_, alpha_, beta_;
  SolverOptions opt_;
  std::vector<Eigen::Quaterniond> q_, q_built_;  // current rotation; the one its stiffness was built with
  std::vector<char> stale_, row_stale_;           // this step rebuilds the tet's / row's (by position) stiffness
  double h_built_ = -1;                           // Δt the stiffness blocks were built for
  std::vector<std::array<Vec3, 4>> grads_;
  std::vector<int> order_, rank_;  // the sweep order: the vertex at each position, each vertex's position
  std::vector<int> colour_start_;  // the first position of each colour, then nv (no two rows of a colour couple)
  std::vector<int> row_, col_, diag_, mirror_;  // block-CSR over positions
  std::vector<int> slot_;             // per incidence m (tet t, corner a), 4 each: the slot of block (a, b) in A_
  std::vector<unsigned char> upper_;  // per incidence: bit b set when b's position ≥ a's (the blocks a row sums)
  std::vector<int> inc_row_, inc_;                       // (tet, corner) pairs at each vertex
  std::vector<char> fixed_p_;                            // fixed flags, by position
  std::vector<Mat3> A_, Pinv_, PV_;  // blocks; inverse diagonal blocks; per tet V·P
  std::vector<std::array<Vec3, 4>> G_, G_old_;  // rotated gradients the blocks hold; the ones they held before
  std::unique_ptr<ThreadPool> pool_;
  bool own_threads_ = true;  // this step may use pool_
  std::vector<MatX3> hist_, dir_, adir_;  // warm starts of the last steps; extrapolation directions, A times them (by position)
  MatX3 fe_;                                                  // elastic forces, by vertex
  MatX3 rhs_, vp_, r_, z_, p_, q_v_, rho_, drho_, s_, t_, y_;  // the solve's vectors, by position
  std::vector<double> red_, red2_;  // per-row parts of the SSOR sums (threads), by position
};

}  // namespace

std::unique_ptr<DeformableModel> make_model(const std::string& kind, const TetMesh& rest, const RestData& rd,
                                            const Material& mat, const SolverOptions& opt) {
  if (kind == "corotational") return std::make_unique<CorotationalFEM>(rest, rd, mat, opt);
  if (kind == "xpbd") return make_xpbd(rest, rd, mat, opt);
  throw InputError("model: expected 'corotational' or 'xpbd', found '" + kind + "'");
}

}  // namespace sim
