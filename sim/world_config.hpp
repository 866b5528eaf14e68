// The World's configuration: time step, response parameters, effects, solver, sleep, with units.
#pragma once
#include "sim/contact/response.hpp"
#include "sim/models/model_factory.hpp"

namespace sim {

struct Effects {
  bool gravity = false;
  Vec3 g = Vec3(0, 0, -9.81);   // m/s²
  bool damping = true;          // Rayleigh damping (off: α = β = 0)
  bool friction = true;         // the f term of eq. (2)
  bool self_collision = false;  // every body that is not wholly fixed also collides with itself
};

struct WorldConfig {
  double dt = 1e-3;  // s
  ResponseParams response;
  Effects effects;
  SolverOptions solver;
  double sleep_velocity = 1e-5;  // m/s: a body slower than this for sleep_steps, touching nothing, sleeps
  int sleep_steps = 20;
  // Probe detection tests only the vertices found within two probe radii at the last full pass,
  // until the probe's travel plus the body's largest vertex displacement since then could bring
  // another vertex inside (then one full pass again). Same contacts as a full pass every step
  // (tested); false = a full pass every step.
  bool probe_candidates = true;
};

}  // namespace sim
