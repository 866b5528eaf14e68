#include "app/analysis/indentation.hpp"

#include <algorithm>
#include <cmath>

#include "app/analysis/metrics.hpp"
#include "sim/world.hpp"

namespace analysis {

using namespace sim;

double hertz_force(double E, double nu, double R, double delta) {
  if (!(delta > 0)) return 0.0;
  const double Es = E / (1.0 - nu * nu);
  return 4.0 / 3.0 * Es * std::sqrt(R) * std::pow(delta, 1.5);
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

}  // namespace analysis
