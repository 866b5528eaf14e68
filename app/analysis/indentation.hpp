// Physical validation: Hertz contact of a rigid sphere (the probe) pressed into an elastic body.
// In: a Scene with one deformable body and a probe moving along −z onto it. Out: per-step
// approach, elastic indentation and feedback force beside F = 4/3·E*·√R·δ^{3/2}, E* = E/(1−ν²).
// Invariants: δ is the indenter's approach (rest top of the body − lowest point of the sphere), as
// in a displacement-controlled experiment; the residual penetration and the body's own largest
// vertex displacement are reported beside it (on coarse meshes the latter is a point-load peak).
#pragma once
#include <vector>

#include "sim/io/scene.hpp"

namespace analysis {

using sim::Scene;
using sim::Vec3;

// Hertz force (N) of a rigid sphere of radius R (m) pressed δ (m) into an elastic half-space.
double hertz_force(double young_modulus, double poisson_ratio, double R, double delta);

struct IndentationSample {
  double t = 0;            // s
  double approach = 0;     // m: rest top of the body − lowest point of the sphere (the prescribed indentation)
  double indentation = 0;  // m: largest downward displacement of a body vertex (the elastic indentation δ)
  double force = 0;        // N: feedback force on the probe along +z
  double hertz = 0;        // N: Hertz force at `approach`
  double max_depth = 0;    // m: residual penetration of the sphere into the mesh
};

struct IndentationResult {
  int vertices = 0, tets = 0;
  double mean_edge = 0;      // m
  double R = 0, E_star = 0;  // m, Pa
  std::vector<IndentationSample> samples;
  // Over the hold (the last `hold_fraction` of the run): means of force, indentation, Hertz force.
  double hold_force = 0, hold_indentation = 0, hold_hertz = 0, hold_approach = 0, hold_depth = 0;
  double rel_error = 0;          // hold_force / hold_hertz − 1 (positive: stiffer than Hertz)
  double rel_error_elastic = 0;  // hold_force / F_Hertz(hold_indentation) − 1: the body's own response
  double rms_loading_error = 0;  // RMS of F/F_H − 1 over the loading samples with approach > 30 % of its maximum
  double ms_per_step = 0;        // median wall time of a step
};

// Runs the scene to its end. Throws InputError unless it has exactly one body and a probe.
IndentationResult run_indentation(const Scene& scene, double hold_fraction = 0.15);

}  // namespace analysis
