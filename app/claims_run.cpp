#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "app/analysis/metrics.hpp"
#include "app/claims_run.hpp"
#include "app/run_support.hpp"

namespace app {

const char kAtScene[] = "at the scene's settings";

std::string sig2(double v) {  // two significant digits, as a user would write a swept k ("180", "5.6")
  char b[32];
  std::snprintf(b, sizeof b, "%.2g", v);
  std::snprintf(b, sizeof b, "%g", std::stod(b));
  return b;
}

namespace {

// RMS distance (m) of the points from their best-fit plane (NAN for fewer than 4).
double plane_rms(const std::vector<sim::Vec3>& pts) {
  if (pts.size() < 4) return NAN;
  sim::Vec3 c = sim::Vec3::Zero();
  for (const sim::Vec3& p : pts) c += p;
  c /= double(pts.size());
  sim::Mat3 C = sim::Mat3::Zero();
  for (const sim::Vec3& p : pts) C += (p - c) * (p - c).transpose();
  Eigen::SelfAdjointEigenSolver<sim::Mat3> es(C);
  return std::sqrt(std::max(es.eigenvalues()[0], 0.0) / double(pts.size()));
}

// The surface triangles around each vertex of B.
std::vector<std::vector<int>> faces_around(const sim::Body& B) {
  std::vector<std::vector<int>> faces_of(B.num_vertices());
  const sim::MatX3i& F = B.rest.faces;
  for (int f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) faces_of[F(f, k)].push_back(f);
  return faces_of;
}

// The contact area of body `body` now: a third of each surface triangle per colliding corner.
double contact_area(const sim::World& w, int body, const std::vector<std::vector<int>>& faces_of) {
  if (body < 0) return 0;
  const sim::Body& B = *w.bodies()[body];
  double area = 0;
  for (int v : w.contact(body).colliding)
    for (int f : faces_of[v]) {
      const sim::Vec3 a = sim::row3(B.state.x, B.rest.faces(f, 0)), b = sim::row3(B.state.x, B.rest.faces(f, 1)),
                      c = sim::row3(B.state.x, B.rest.faces(f, 2));
      area += (b - a).cross(c - a).norm() / 6.0;
    }
  return area;
}

// The colliding points of the pair's bodies now (body–body: how far they lie from one plane).
void colliding_points(const sim::World& w, const std::vector<int>& pair, std::vector<sim::Vec3>& pts) {
  pts.clear();
  for (int bi : pair)
    for (int v : w.contact(bi).colliding) pts.push_back(sim::row3(w.bodies()[bi]->state.x, v));
}

// The run's force smoothness, penetration and force error over its measured window: a probe
// scene's whole path, a body–body scene's second half, once the initial overlap has been pushed
// apart (its resting contact).
void measure(Outcome& o, const std::vector<double>& depth, bool probe, const Reference* ref) {
  const size_t from = probe ? 0 : o.force.size() / 2;
  const analysis::Continuity c = analysis::force_continuity(
      std::vector<sim::Vec3>(o.force.begin() + static_cast<std::ptrdiff_t>(from), o.force.end()));
  o.mean_force = c.mean_force;
  o.smooth = c.mean_force > 0 ? c.rms_jump / c.mean_force : 0;
  int in_contact = 0;
  for (size_t k = from; k < depth.size(); ++k) {
    o.peak_mm = std::max(o.peak_mm, depth[k] * 1e3);
    if (depth[k] > 0) o.residual_mm += depth[k] * 1e3, ++in_contact;
  }
  if (in_contact) o.residual_mm /= in_contact;
  // The force error against the fine reference, sampled at this run's step times.
  if (ref) {
    double e2 = 0, r2 = 0;
    for (size_t k = from; k < o.force.size(); ++k) {
      const size_t j = (k + 1) * static_cast<size_t>(ref->stride) - 1;
      if (j >= ref->f.size()) break;
      e2 += (o.force[k] - ref->f[j]).squaredNorm();
      r2 += ref->f[j].squaredNorm();
    }
    if (r2 > 0) o.force_error = std::sqrt(e2 / r2);
  }
}

}  // namespace

Outcome run_one(const std::string& file, const std::vector<std::string>& sets, const Reference* ref,
                std::vector<sim::Vec3>* all_forces) {
  Outcome o;
  const sim::Scene s = sim::load_scene(file, sets);
  sim::World w = sim::build_world(s);
  const std::vector<int> pair = pair_bodies(s);
  const bool probe = w.has_probe();
  const int steps = s.steps();
  // The body whose contact surface is measured, and its surface triangles around each vertex.
  int body = pair.empty() ? -1 : pair[0];
  for (const auto& [a, b] : s.pairs)
    if (probe && b == sim::kProbe) body = a;
  std::vector<std::vector<int>> faces_of;
  if (body >= 0) faces_of = faces_around(*w.bodies()[body]);
  std::vector<double> depth;
  double tsum = 0;
  int tn = 0;
  std::vector<sim::Vec3> pts;
  std::vector<double> walls;
  walls.reserve(static_cast<size_t>(steps));
  try {
    for (int k = 0; k < steps; ++k) {
      const sim::StepReport r = w.step();
      walls.push_back(r.wall_ms);
      o.force.push_back(probe ? r.probe_force : pair.empty() ? sim::Vec3::Zero() : net_response(w, pair[0]));
      depth.push_back(r.max_depth);
      if (r.n_colliding > 0) tsum += r.torque_error, ++tn, o.torque_max = std::max(o.torque_max, r.torque_error);
      o.contact_steps += r.n_colliding > 0;
      if (body < 0) continue;
      colliding_points(w, pair, pts);
      o.t.push_back(r.t);
      o.depth_mm.push_back(r.max_depth * 1e3);
      o.area_mm2.push_back(contact_area(w, body, faces_of) * 1e6);
      o.interface_mm.push_back(probe ? NAN : plane_rms(pts) * 1e3);
    }
  } catch (const sim::NumericalError& e) {
    o.diverged = true;
    o.why = e.what();
    return o;
  }
  o.step_ms = analysis::step_time_stats(walls, s.world.dt * 1e3);
  if (all_forces) *all_forces = o.force;
  measure(o, depth, probe, ref);
  o.torque_mean = tn ? tsum / tn : 0;
  // The interface of a body–body pair at the end: the last step's points and their plane.
  o.end_colliding = static_cast<int>(pts.size());
  // (Per step it is drawn only without a probe; with one, the pair's interface is measured here.)
  o.interface_rms_mm = !probe && !o.interface_mm.empty() ? o.interface_mm.back() : plane_rms(pts) * 1e3;
  return o;
}

// The body whose contact surface claims measures: a pair's first body, or the probed body.
std::string surface_body_name(const sim::Scene& s) {
  const std::vector<int> pair = pair_bodies(s);
  if (!s.probe && !pair.empty()) return s.bodies[pair[0]].name;
  for (const auto& [a, b] : s.pairs)
    if (b == sim::kProbe) return s.bodies[a].name;
  return "?";
}

}  // namespace app
