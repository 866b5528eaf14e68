#include "app/analysis/validation.hpp"

#include <algorithm>
#include <cmath>

#include "sim/world.hpp"

namespace sim {

double hertz_force(double E, double nu, double R, double delta) {
  if (!(delta > 0)) return 0.0;
  const double Es = E / (1.0 - nu * nu);
  return 4.0 / 3.0 * Es * std::sqrt(R) * std::pow(delta, 1.5);
}

double relative_l2_resampled(const std::vector<double>& t_ref, const std::vector<Vec3>& F_ref,
                             const std::vector<double>& t, const std::vector<Vec3>& F) {
  const size_t n = std::min(t.size(), F.size());
  double num = 0, den = 0;
  for (size_t k = 0; k < t_ref.size() && k < F_ref.size(); ++k) {
    Vec3 f = Vec3::Zero();
    if (n > 0) {
      const auto it = std::lower_bound(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(n), t_ref[k]);
      const size_t j = static_cast<size_t>(it - t.begin());
      if (j == 0) f = F[0];
      else if (j >= n) f = F[n - 1];
      else {
        const double span = t[j] - t[j - 1];
        const double a = span > 0 ? (t_ref[k] - t[j - 1]) / span : 1.0;
        f = (1 - a) * F[j - 1] + a * F[j];
      }
    }
    num += (f - F_ref[k]).squaredNorm();
    den += F_ref[k].squaredNorm();
  }
  return den > 0 ? std::sqrt(num / den) : 0.0;
}

std::vector<bool> pareto_front(const std::vector<double>& cost, const std::vector<double>& err) {
  const size_t n = std::min(cost.size(), err.size());
  std::vector<bool> on(n, false);
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(err[i]) || !std::isfinite(cost[i])) continue;
    bool dominated = false;
    for (size_t j = 0; j < n && !dominated; ++j)
      dominated = j != i && std::isfinite(err[j]) && cost[j] <= cost[i] && err[j] <= err[i] &&
                  (cost[j] < cost[i] || err[j] < err[i]);
    on[i] = !dominated;
  }
  return on;
}

IndentationResult run_indentation(const Scene& scene, double hold_fraction) {
  if (scene.bodies.size() != 1 || !scene.probe)
    throw InputError(scene.file + ": expected one body and a probe for an indentation test");
  World w = build_world(scene);
  const Body& b = *w.bodies()[0];
  const Material& m = b.cfg.material;
  IndentationResult res;
  res.vertices = b.num_vertices();
  res.tets = static_cast<int>(b.cfg.mesh.T.rows());
  res.mean_edge = mesh_stats(b.cfg.mesh).mean_edge_length;
  res.R = scene.probe->radius;
  res.E_star = m.young_modulus / (1.0 - m.poisson_ratio * m.poisson_ratio);
  const MatX3& X = b.cfg.mesh.V;
  // Rest top under the probe: the highest vertex within R/2 of the probe's axis.
  const Vec3 p0 = w.probe_position();
  double top = -1e300;
  for (int v = 0; v < X.rows(); ++v)
    if (std::hypot(X(v, 0) - p0.x(), X(v, 1) - p0.y()) <= 0.5 * res.R) top = std::max(top, X(v, 2));
  if (top < -1e299) throw InputError(scene.file + ": expected the probe above the body");
  const int n = scene.steps();
  std::vector<double> ms;
  ms.reserve(n);
  for (int s = 0; s < n; ++s) {
    const StepReport r = w.step();
    ms.push_back(r.ms.total());
    IndentationSample sm;
    sm.t = r.t;
    sm.approach = top - (w.probe_position().z() - res.R);
    sm.indentation = (X.col(2) - b.state.x.col(2)).maxCoeff();
    sm.force = r.probe_force.z();
    sm.hertz = hertz_force(m.young_modulus, m.poisson_ratio, res.R, sm.approach);
    sm.max_depth = r.max_depth;
    res.samples.push_back(sm);
  }
  const int h0 = std::clamp(static_cast<int>(std::floor(n * (1.0 - hold_fraction))), 0, n - 1);
  for (int s = h0; s < n; ++s) {
    const auto& sm = res.samples[s];
    res.hold_force += sm.force, res.hold_indentation += sm.indentation, res.hold_approach += sm.approach;
    res.hold_depth += sm.max_depth;
  }
  const double k = 1.0 / (n - h0);
  res.hold_force *= k, res.hold_indentation *= k, res.hold_approach *= k, res.hold_depth *= k;
  res.hold_hertz = hertz_force(m.young_modulus, m.poisson_ratio, res.R, res.hold_approach);
  res.rel_error = res.hold_hertz > 0 ? res.hold_force / res.hold_hertz - 1.0 : 0.0;
  const double fe = hertz_force(m.young_modulus, m.poisson_ratio, res.R, res.hold_indentation);
  res.rel_error_elastic = fe > 0 ? res.hold_force / fe - 1.0 : 0.0;
  double dmax = 0, e2 = 0;
  int ne = 0;
  for (const auto& sm : res.samples) dmax = std::max(dmax, sm.approach);
  for (int s = 0; s < h0; ++s) {
    const auto& sm = res.samples[s];
    if (sm.approach > 0.3 * dmax && sm.hertz > 0) e2 += std::pow(sm.force / sm.hertz - 1.0, 2), ++ne;
  }
  res.rms_loading_error = ne ? std::sqrt(e2 / ne) : 0.0;
  res.ms_per_step = median(std::move(ms));
  return res;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  return v[m];
}

Continuity force_continuity(const std::vector<Vec3>& f) {
  Continuity c;
  const size_t n = f.size();
  c.samples = static_cast<int>(n);
  double sum_sq = 0, sum_f = 0;
  for (size_t i = 0; i < n; ++i) {
    const double m = f[i].norm();
    sum_f += m;
    c.max_force = std::max(c.max_force, m);
    if (i == 0) continue;
    const double j = (f[i] - f[i - 1]).norm();
    c.max_jump = std::max(c.max_jump, j);
    sum_sq += j * j;
  }
  if (n > 1) c.rms_jump = std::sqrt(sum_sq / double(n - 1));
  if (n > 0) c.mean_force = sum_f / double(n);
  return c;
}


}  // namespace sim
