#include "sim/models/xpbd.hpp"

#include <chrono>
#include <cmath>

namespace sim {
namespace {

class XPBD final : public DeformableModel {
 public:
  XPBD(const TetMesh& rest, const RestData& rd, const Material& mat, const SolverOptions& opt)
      : T_(rest.T), rd_(rd), alpha_damp_(mat.rayleigh_alpha), opt_(opt) {
    const int nv = static_cast<int>(rest.V.rows());
    std::vector<double> ev;  // edge share of volume
    for (int i = 0; i < nv; ++i)
      for (int j : rd.adj.of(i))
        if (j > i) {
          ei_.push_back(i);
          ej_.push_back(j);
          L0_.push_back((rest.V.row(i) - rest.V.row(j)).norm());
        }
    ev.assign(ei_.size(), 0.0);
    static constexpr int E[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    for (int t = 0; t < T_.rows(); ++t)
      for (auto& e : E) {
        int a = std::min(T_(t, e[0]), T_(t, e[1])), b = std::max(T_(t, e[0]), T_(t, e[1]));
        ev[edge_index(a, b)] += rd.volume[t] / 6.0;
      }
    comp_e_.resize(ei_.size());
    for (size_t k = 0; k < ei_.size(); ++k) comp_e_[k] = L0_[k] * L0_[k] / (mat.young_modulus * ev[k]);
    const double nu = std::min(mat.poisson_ratio, 0.49);
    const double K = mat.young_modulus / (3.0 * (1.0 - 2.0 * nu));
    comp_v_.resize(T_.rows());
    for (int t = 0; t < T_.rows(); ++t) comp_v_[t] = rd.volume[t] / K;
  }
  const char* name() const override { return "xpbd"; }

  double elastic_energy(const MatX3& x) const override {
    double e = 0;
    for (size_t k = 0; k < ei_.size(); ++k) {
      double C = (x.row(ei_[k]) - x.row(ej_[k])).norm() - L0_[k];
      e += 0.5 * C * C / comp_e_[k];
    }
    for (int t = 0; t < T_.rows(); ++t) {
      double C = volume(x, t) - rd_.volume[t];
      e += 0.5 * C * C / comp_v_[t];
    }
    return e;
  }
  void elastic_forces(const MatX3& x, MatX3& f) const override {
    f.setZero(x.rows(), 3);
    for (size_t k = 0; k < ei_.size(); ++k) {
      Eigen::RowVector3d d = x.row(ei_[k]) - x.row(ej_[k]);
      double l = d.norm();
      if (l <= 0) continue;
      Eigen::RowVector3d g = ((l - L0_[k]) / comp_e_[k] / l) * d;
      f.row(ei_[k]) -= g;
      f.row(ej_[k]) += g;
    }
    for (int t = 0; t < T_.rows(); ++t) {
      double C = volume(x, t) - rd_.volume[t];
      Vec3 g[4];
      vol_grads(x, t, g);
      for (int a = 0; a < 4; ++a) f.row(T_(t, a)) -= (C / comp_v_[t] * g[a]).transpose();
    }
  }

  StepStats step(BodyState& s, const StepInputs& in) override {
    if (in.fixed_load) throw InputError("xpbd: fixed-vertex loads (two-way attachments) need the corotational model");
    const auto t0 = Clock::now();
    const int nv = static_cast<int>(s.x.rows());
    const double h = in.dt;
    auto fixed = [&](int i) { return in.fixed && (*in.fixed)[i]; };
    w_.resize(nv);
    x_prev_ = s.x;
    for (int i = 0; i < nv; ++i) {
      if (fixed(i)) {
        w_[i] = 0;
        Eigen::RowVector3d vf = in.v_fixed ? Eigen::RowVector3d(in.v_fixed->row(i)) : Eigen::RowVector3d::Zero();
        s.x.row(i) += h * vf;
        continue;
      }
      w_[i] = 1.0 / rd_.mass[i];
      Eigen::RowVector3d a = Eigen::RowVector3d::Zero();
      if (in.f_ext) a += in.f_ext->row(i) * w_[i];
      if (in.gravity_on) a += in.gravity.transpose();
      s.v.row(i) += h * a;
      s.x.row(i) += h * s.v.row(i);
    }
    const double h2 = h * h;
    lam_e_.assign(ei_.size(), 0.0);
    lam_v_.assign(T_.rows(), 0.0);
    for (int it = 0; it < opt_.xpbd_iterations; ++it) {
      for (size_t k = 0; k < ei_.size(); ++k) {
        int i = ei_[k], j = ej_[k];
        double wsum = w_[i] + w_[j];
        if (wsum <= 0) continue;
        Eigen::RowVector3d d = s.x.row(i) - s.x.row(j);
        double l = d.norm();
        if (l < 1e-12 * L0_[k]) continue;
        double C = l - L0_[k];
        const double at = comp_e_[k] / h2;
        double dl = (-C - at * lam_e_[k]) / (wsum + at);
        lam_e_[k] += dl;
        Eigen::RowVector3d n = d / l;
        s.x.row(i) += w_[i] * dl * n;
        s.x.row(j) -= w_[j] * dl * n;
      }
      for (int t = 0; t < T_.rows(); ++t) {
        Vec3 g[4];
        vol_grads(s.x, t, g);
        double wsum = 0;
        for (int a = 0; a < 4; ++a) wsum += w_[T_(t, a)] * g[a].squaredNorm();
        if (wsum <= 1e-30) continue;
        double C = volume(s.x, t) - rd_.volume[t];
        const double at = comp_v_[t] / h2;
        double dl = (-C - at * lam_v_[t]) / (wsum + at);
        lam_v_[t] += dl;
        for (int a = 0; a < 4; ++a) s.x.row(T_(t, a)) += (w_[T_(t, a)] * dl * g[a]).transpose();
      }
    }
    const double damp = std::max(0.0, 1.0 - alpha_damp_ * h);
    double d2 = 0;
    for (int i = 0; i < nv; ++i) {
      const Eigen::RowVector3d dx = s.x.row(i) - x_prev_.row(i);
      d2 = std::max(d2, dx.squaredNorm());
      s.v.row(i) = dx / h * damp;
    }
    if (!s.x.allFinite() || !s.v.allFinite()) throw NumericalError("xpbd: non-finite state after the step");
    StepStats st;
    st.iterations = opt_.xpbd_iterations;
    st.max_displacement = std::sqrt(d2);
    st.max_speed = st.max_displacement / h * damp;
    st.ms.solve = ms_between(t0);
    return st;
  }

 private:
  size_t edge_index(int a, int b) const {
    // Edges were pushed in (i ascending, j ascending) order: binary search.
    size_t lo = 0, hi = ei_.size();
    while (lo < hi) {
      size_t mid = (lo + hi) / 2;
      if (ei_[mid] < a || (ei_[mid] == a && ej_[mid] < b)) lo = mid + 1;
      else hi = mid;
    }
    return lo;
  }
  double volume(const MatX3& x, int t) const {
    return tet_signed_volume(row3(x, T_(t, 0)), row3(x, T_(t, 1)), row3(x, T_(t, 2)), row3(x, T_(t, 3)));
  }
  void vol_grads(const MatX3& x, int t, Vec3 g[4]) const {
    Vec3 p0 = row3(x, T_(t, 0)), p1 = row3(x, T_(t, 1)), p2 = row3(x, T_(t, 2)), p3 = row3(x, T_(t, 3));
    g[1] = (p2 - p0).cross(p3 - p0) / 6.0;
    g[2] = (p3 - p0).cross(p1 - p0) / 6.0;
    g[3] = (p1 - p0).cross(p2 - p0) / 6.0;
    g[0] = -(g[1] + g[2] + g[3]);
  }
  MatX4i T_;
  const RestData& rd_;
  double alpha_damp_;
  SolverOptions opt_;
  std::vector<int> ei_, ej_;
  std::vector<double> L0_, comp_e_, comp_v_, w_, lam_e_, lam_v_;
  MatX3 x_prev_;
};

}  // namespace

std::unique_ptr<DeformableModel> make_xpbd(const TetMesh& rest, const RestData& rd, const Material& mat,
                                           const SolverOptions& opt) {
  return std::make_unique<XPBD>(rest, rd, mat, opt);
}

}  // namespace sim
