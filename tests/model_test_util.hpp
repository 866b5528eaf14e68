// Models on small meshes for the deformable-model tests: a fixture that builds one, a small ball,
// a twisted ball held at its base, and the kinetic energy.
#pragma once
#include <functional>
#include <memory>

#include "sim/mesh/mesher.hpp"
#include "sim/models/model_factory.hpp"

namespace sim::test {

struct Fixture {
  TetMesh mesh;
  RestData rd;
  Material mat;
  SolverOptions opt;
  std::unique_ptr<DeformableModel> model;
  Fixture(const std::string& kind, TetMesh m, Material mt = Material{}) : mesh(std::move(m)), mat(mt) {
    validate_mesh(mesh, "test");
    rd = compute_rest_data(mesh, mat.density);
    model = make_model(kind, mesh, rd, mat, opt);
  }
};
inline TetMesh small_sphere() { return mesh_shape(ShapeSpec{"sphere", Vec3(0.01, 0, 0), 0.004}); }

inline TetMesh twisted_ball_mesh() { return mesh_shape(ShapeSpec{"sphere", Vec3(0.02, 0.02, 0.02), 0.005}); }
// A 2 cm ball (twisted_ball_mesh) held at its base (z < −12 mm, at rest) with its top cap
// (z > 12 mm) turned about z at `rate` rad/s by prescribed velocities, so the tets between turn at
// different rates; stepped `steps` times at Δt = 1 ms by a co-rotational model with the options
// `set` leaves (gravity on if asked). Returns the state; `iterations`, if given, the CG iterations
// summed over the steps.
inline BodyState twisted_ball(double rate, int steps, const std::function<void(SolverOptions&)>& set,
                              bool gravity = false, long* iterations = nullptr) {
  const TetMesh m = twisted_ball_mesh();
  const int n = static_cast<int>(m.V.rows());
  std::vector<uint8_t> fixed(n, 0);
  MatX3 vfix = MatX3::Zero(n, 3);
  for (int i = 0; i < n; ++i) {
    fixed[i] = m.V(i, 2) < -0.012 || m.V(i, 2) > 0.012;
    if (m.V(i, 2) > 0.012) vfix.row(i) = (rate * Vec3::UnitZ().cross(row3(m.V, i))).transpose();
  }
  Fixture f("corotational", m);
  set(f.opt);
  f.model = make_model("corotational", f.mesh, f.rd, f.mat, f.opt);
  BodyState s{m.V, MatX3::Zero(n, 3)};
  StepInputs in;
  in.dt = 1e-3;
  in.gravity_on = gravity;
  in.fixed = &fixed;
  in.v_fixed = &vfix;
  long it = 0;
  for (int k = 0; k < steps; ++k) it += f.model->step(s, in).iterations;
  if (iterations) *iterations = it;
  return s;
}
inline double kinetic(const BodyState& s, const RestData& rd) {
  double e = 0;
  for (int i = 0; i < s.v.rows(); ++i) e += 0.5 * rd.mass[i] * s.v.row(i).squaredNorm();
  return e;
}
}  // namespace sim::test
