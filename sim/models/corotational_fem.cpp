#include "sim/models/corotational_fem.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "sim/models/block_kernels_avx2.hpp"
#include "sim/models/block_kernels_scalar.hpp"

namespace sim {
namespace {

// A·x for a 3×3 block, inline, entry by entry in the order Eigen 3.4's (out-of-line) 3×3 product
// takes — rows 0 and 1 (p0 + p1) + p2, row 2 p0 + (p1 + p2) — so the result is bitwise Eigen's
// (the pinned state hash) without a call per turned tet's gradient.
SIM_INLINE Vec3 mul3(const Mat3& A, const Vec3& x) {
  return Vec3((A(0, 0) * x[0] + A(0, 1) * x[1]) + A(0, 2) * x[2], (A(1, 0) * x[0] + A(1, 1) * x[1]) + A(1, 2) * x[2],
              A(2, 0) * x[0] + (A(2, 1) * x[1] + A(2, 2) * x[2]));
}

}  // namespace

CorotationalFEM::CorotationalFEM(const TetMesh& rest, const RestData& rd, const Material& mat, const SolverOptions& opt)
    : T_(rest.T),
      rd_(rd),
      mu_(mat.lame_mu()),
      lambda_(mat.lame_lambda()),
      alpha_(mat.rayleigh_alpha),
      beta_(mat.rayleigh_beta),
      opt_(opt),
      A_(rd.adj),
      pool_(opt.threads > 1 ? std::make_unique<ThreadPool>(opt.threads) : nullptr),
      cg_(A_, opt, pool_.get()) {
  const int nv = static_cast<int>(rest.V.rows()), nt = static_cast<int>(T_.rows());
  q_.assign(nt, Eigen::Quaterniond::Identity());
  // Per (tet, corner a), by tet: the slots of blocks (a, b), and which b sit on or above a's row
  // position (reordered by incidence below).
  std::vector<int> slot_t(static_cast<size_t>(nt) * 16);
  std::vector<unsigned char> upper_t(static_cast<size_t>(nt) * 4, 0);
  for (int t = 0; t < nt; ++t)
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) {
        const int r = A_.rank[T_(t, a)], c = A_.rank[T_(t, b)];
        slot_t[static_cast<size_t>(t) * 16 + a * 4 + b] = A_.slot(r, c);
        if (c >= r) upper_t[static_cast<size_t>(t) * 4 + a] |= static_cast<unsigned char>(1u << b);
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
  // them (stored by tet, a row's ~17 tets would be ~17 scattered cache lines).
  slot_.resize(static_cast<size_t>(nt) * 16);
  upper_.resize(static_cast<size_t>(nt) * 4);
  for (size_t m = 0; m < inc_.size(); ++m) {
    const size_t ta = static_cast<size_t>(inc_[m]);  // t * 4 + a
    upper_[m] = upper_t[ta];
    for (int b = 0; b < 4; ++b) slot_[m * 4 + b] = slot_t[ta * 4 + b];
  }
  q_built_.assign(nt, Eigen::Quaterniond::Identity());
  stale_.assign(nt, 1);
  row_stale_.assign(nv, 1);
  PV_.resize(nt);
  G_.resize(nt);
  G_old_.resize(nt);
}

TetKernel CorotationalFEM::kernel(const MatX3& x, int max_iter, double tol) const {
  return TetKernel{x, T_, rd_.Dm_inv, rd_.volume, mu_, lambda_, max_iter, tol};
}
// Every tet's V·P (and R, if asked) at x from a cold start, converged to 1e-12 rad (forces and
// energy).
void CorotationalFEM::converged_rotations(const MatX3& x, std::vector<Mat3>& PV, std::vector<Mat3>* R) const {
  const int nt = static_cast<int>(T_.rows());
  std::vector<Eigen::Quaterniond> q(nt, Eigen::Quaterniond::Identity());
  PV.resize(nt);
  if (R) R->resize(nt);
  corotate_tets(kernel(x, 100, 1e-12), 0, nt, q.data(), R ? R->data() : nullptr, PV.data());
}
Mat3 CorotationalFEM::deformation_gradient(const MatX3& x, int t) const {
  Vec3 x0 = row3(x, T_(t, 0));
  Mat3 Ds;
  for (int k = 0; k < 3; ++k) Ds.col(k) = row3(x, T_(t, k + 1)) - x0;
  return Ds * rd_.Dm_inv[t];
}
// The co-rotated linear strain ε = sym(RᵀF) − I.
Mat3 CorotationalFEM::strain(const Mat3& F, const Mat3& R) {
  const Mat3 S = R.transpose() * F;
  return 0.5 * (S + S.transpose()) - Mat3::Identity();
}

bool CorotationalFEM::use_avx() const { return opt_.simd && simd_available(); }

// The per-vertex gather of step() over vertices [i0, i1): elastic forces and stiffness rows.
// B: the block entries' code (ScalarBlocks / AvxBlocks, bitwise the same).
template <class B>
SIM_INLINE void CorotationalFEM::assemble_rows(int i0, int i1, double h, double cK, bool rebuild_all) {
  const auto& M = rd_.mass;
  for (int i = i0; i < i1; ++i) {
    const int r = A_.rank[i];
    int turned = 0;
    for (int m = inc_row_[i]; m < inc_row_[i + 1]; ++m) turned += stale_[inc_[m] >> 2];
    row_stale_[r] = turned > 0;
    // Afresh when at least half the row's tets turned (the update would cost as much).
    const bool afresh =
        rebuild_all || (turned > 0 && !opt_.stiffness_incremental) || 2 * turned >= inc_row_[i + 1] - inc_row_[i];
    if (afresh)
      for (int k = A_.diag[r]; k < A_.row[r + 1]; ++k) A_.blocks[k].setZero();
    Vec3 f = Vec3::Zero();
    for (int m = inc_row_[i]; m < inc_row_[i + 1]; ++m) {
      const int t = inc_[m] >> 2, a = inc_[m] & 3;
      f.noalias() -= PV_[t] * rd_.grads[t][a];
      if (!afresh && !stale_[t]) continue;
      // Tet t's blocks (a, b) for the b on or after a's row position (upper_), with its rotated
      // gradients: added (afresh), or changed from the gradients they were built with (G_old_).
      const double V = rd_.volume[t] * cK;
      const std::array<Vec3, 4>& g = G_[t];
      const ScaledGrad ga{(V * lambda_) * g[a], (V * mu_) * g[a]};
      const size_t base = static_cast<size_t>(m) * 4;
      const unsigned up = upper_[m];
      if (afresh) {
        for (int b = 0; b < 4; ++b)
          if (up >> b & 1u) B::add_block(A_.blocks[slot_[base + b]], ga, g[b], ga.m.dot(g[b]));
      } else {
        const std::array<Vec3, 4>& o = G_old_[t];
        const ScaledGrad oa{(V * lambda_) * o[a], (V * mu_) * o[a]};
        for (int b = 0; b < 4; ++b)
          if (up >> b & 1u)
            B::update_block(A_.blocks[slot_[base + b]], ga, oa, g[b], o[b], ga.m.dot(g[b]) - oa.m.dot(o[b]));
      }
    }
    if (afresh) A_.blocks[A_.diag[r]].diagonal().array() += M[i] * (1.0 + h * alpha_);
    fe_.row(i) = f.transpose();
  }
}
SIM_AVX2_FN void CorotationalFEM::assemble_rows_avx(int i0, int i1, double h, double cK, bool rebuild_all) {
  assemble_rows<AvxBlocks>(i0, i1, h, cK, rebuild_all);
}
void CorotationalFEM::elastic_forces(const MatX3& x, MatX3& f) const {
  const int nt = static_cast<int>(T_.rows());
  std::vector<Mat3> PV;
  converged_rotations(x, PV);
  f.setZero(x.rows(), 3);
  for (int t = 0; t < nt; ++t)
    for (int a = 0; a < 4; ++a) f.row(T_(t, a)) -= (PV[t] * rd_.grads[t][a]).transpose();
}

double CorotationalFEM::elastic_energy(const MatX3& x) const {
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

// Per tet, independent: deformation gradient, warm-started rotation, the stress times the
// volume (PV = V·R·σ) and the rotated, scaled shape-function gradients. Returns whether every
// tet's stiffness is rebuilt.
bool CorotationalFEM::rotate_tets(const BodyState& s, double h) {
  const int nt = static_cast<int>(T_.rows());
  // A tet's stiffness is rebuilt (G_ from the current R) when its rotation has turned more than
  // stiffness_reuse since the last build, or Δt changed; |vec(q_a⁻¹q)| = sin(angle / 2).
  const bool rebuild_all = h != h_built_ || opt_.stiffness_reuse <= 0;
  h_built_ = h;
  const double half_sin = std::sin(0.5 * opt_.stiffness_reuse);
  // R is formed for the turned tets only (rotation_matrix: bitwise the kernel's R).
  const TetKernel tk = kernel(s.x, opt_.rotation_iterations, opt_.rotation_tolerance);
  par(
      nt,
      [&](int t0, int t1) {
        corotate_tets(tk, t0, t1, q_.data(), nullptr, PV_.data(), opt_.simd);
        for (int t = t0; t < t1; ++t) {
          const bool turned = rebuild_all || (q_built_[t].conjugate() * q_[t]).vec().norm() > half_sin;
          stale_[t] = turned;
          if (!turned) continue;
          q_built_[t] = q_[t];
          if (!rebuild_all) G_old_[t] = G_[t];
          const Mat3 R = rotation_matrix(q_[t]);
          for (int a = 0; a < 4; ++a) G_[t][a] = mul3(R, rd_.grads[t][a]);
        }
      },
      512);
  return rebuild_all;
}

void CorotationalFEM::assemble(int nv, double h, double cK, bool rebuild_all) {
  // Per vertex, independent (a gather over the tets at vertex i, in ascending tet order, in
  // vertex order for the tets' locality): the elastic force f_i = −Σ V·P·g_a and the stiffness
  // blocks of i's row, r = A_.rank[i]. No row is written by two items, so any thread count sums in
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
  par(
      nv,
      [&](int i0, int i1) {
        if (avx) assemble_rows_avx(i0, i1, h, cK, rebuild_all);
        else assemble_rows<ScalarBlocks>(i0, i1, h, cK, rebuild_all);
      },
      256);
  // The blocks below the diagonal, as transposes, from the rows that rebuilt theirs.
  par(
      nv, [&](int r0, int r1) { A_.mirror_lower(row_stale_, r0, r1); }, 256);
}

// The right-hand side M v + h f (in the system's row order) and the residual's scale.
double CorotationalFEM::build_rhs(const BodyState& s, const StepInputs& in, double h) {
  const int nv = static_cast<int>(s.x.rows());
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
    rhs_.row(A_.rank[i]) = M[i] * s.v.row(i) + h * f;
    if (in.fixed && (*in.fixed)[i]) continue;
    mv2 += M[i] * M[i] * s.v.row(i).squaredNorm();
    fe2 += fe_.row(i).squaredNorm();
    if (in.f_ext) fx2 += in.f_ext->row(i).squaredNorm();
    if (in.gravity_on) mg2 += M[i] * M[i];
  }
  const double scale = std::sqrt(mv2) + h * (std::sqrt(fe2) + std::sqrt(fx2) + std::sqrt(mg2) * in.gravity.norm());
  return scale;
}

void CorotationalFEM::start_velocities(const BodyState& s, const StepInputs& in) {
  const int nv = static_cast<int>(s.x.rows());
  // v⁺ warm-started from v; fixed vertices take their prescribed velocities.
  MatX3& vp = cg_.x();
  std::vector<char>& fixed_p = cg_.fixed();
  vp.resize(nv, 3);
  fixed_p.resize(nv);
  for (int r = 0; r < nv; ++r) {
    const int i = A_.order[r];
    fixed_p[r] = in.fixed && (*in.fixed)[i];
    if (fixed_p[r]) vp.row(r) = in.v_fixed ? Eigen::RowVector3d(in.v_fixed->row(i)) : Eigen::RowVector3d::Zero();
    else vp.row(r) = s.v.row(i);
  }
}

void CorotationalFEM::prepare(const BodyState& s, double dt) {
  h_built_ = -1;  // everything afresh
  const bool rebuild_all = rotate_tets(s, dt);
  assemble(static_cast<int>(s.x.rows()), dt, dt * beta_ + dt * dt, rebuild_all);
  cg_.invert_diagonal(row_stale_);
}

StepStats CorotationalFEM::step(BodyState& s, const StepInputs& in) {
  const int nv = static_cast<int>(s.x.rows());
  const double h = in.dt;
  const double cK = h * beta_ + h * h;
  own_threads_ = in.own_threads;
  const Clock::time_point t_rotate = Clock::now();
  const bool rebuild_all = rotate_tets(s, h);
  const Clock::time_point t_assemble = Clock::now();
  assemble(nv, h, cK, rebuild_all);
  const Clock::time_point t_solve = Clock::now();
  const double scale = build_rhs(s, in, h);
  start_velocities(s, in);
  MatX3& vp = cg_.x();
  const CgStats cs = cg_.solve(rhs_, row_stale_, scale, own_threads_);
  StepStats st;
  st.iterations = cs.iterations;
  st.residual = cs.residual;
  if (in.fixed_load) {
    if (!in.fixed) throw std::invalid_argument("fixed_load: expected fixed flags");
    fixed_loads(*in.fixed, in.dt, *in.fixed_load);
  }
  for (int r = 0; r < nv; ++r) s.v.row(A_.order[r]) = vp.row(r);
  if (!s.v.allFinite()) throw NumericalError("corotational FEM: the linear solve produced non-finite velocities");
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

// StepInputs::fixed_load, by vertex, after the solve: at a fixed vertex i, the elastic force of
// the implicit step, f_e − h·K v⁺ (K as the system holds it, with the tets' lagged gradients G_),
// over i's tets that have a free vertex — a tet whose four vertices are all fixed moves as they
// are prescribed, so its stress is the prescriber's business. The stiffness damping (β) is left
// out. Zero rows elsewhere.
void CorotationalFEM::fixed_loads(const std::vector<uint8_t>& fixed, double h, MatX3& out) const {
  const int nv = static_cast<int>(fixed.size());
  out.setZero(nv, 3);
  for (int i = 0; i < nv; ++i) {
    if (!fixed[i]) continue;
    Vec3 f = Vec3::Zero();
    for (int m = inc_row_[i]; m < inc_row_[i + 1]; ++m) {
      const int t = inc_[m] >> 2, a = inc_[m] & 3;
      if (fixed[T_(t, 0)] && fixed[T_(t, 1)] && fixed[T_(t, 2)] && fixed[T_(t, 3)]) continue;
      f.noalias() -= PV_[t] * rd_.grads[t][a];
      // (K_t v)_a = V Σ_b λ ĝ_a (ĝ_b·v_b) + μ ĝ_b (ĝ_a·v_b) + μ (ĝ_a·ĝ_b) v_b
      const std::array<Vec3, 4>& g = G_[t];
      Vec3 kv = Vec3::Zero();
      for (int b = 0; b < 4; ++b) {
        const Vec3 vb = row3(cg_.x(), A_.rank[T_(t, b)]);
        kv += lambda_ * g[b].dot(vb) * g[a] + mu_ * g[a].dot(vb) * g[b] + mu_ * g[a].dot(g[b]) * vb;
      }
      f -= (h * rd_.volume[t]) * kv;
    }
    out.row(i) = f.transpose();
  }
}
}  // namespace sim
