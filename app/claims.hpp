// `claims`: the paper's method and the standard penalties each swept over its own parameter, in
// the plane of force smoothness (RMS jump / mean of the contact force) against accuracy (residual
// penetration), with the explicit baselines' stability limit of k derived from the scene's
// masses and Δt and measured. In: a scene with a probe or a body–body pair. Out: DIR/claims.csv,
// stable_k.csv, claims.md, trade_off.png and .svg, each written atomically.
#pragma once
#include <string>
#include <vector>

#include "sim/io/scene.hpp"

namespace app {

struct ClaimsOptions {
  std::string scene;
  std::string out = "out/claims";
  std::vector<std::string> sets;
  double duration = 0;  // s; 0 = the scene's
  std::string backend = "osmesa";
  bool images = true;
  bool quiet = false;
};
int run_claims(const ClaimsOptions& opt);

// The explicit baselines' stability estimate 4·m/Δt² (N/m): m the median mass of the free
// surface vertices of the bodies that collide, a typical colliding point (sim/METHOD.md,
// Baselines). The implicit elastic solve damps the push, so the measured limit lies above it.
double baseline_stiffness_limit(const sim::Scene& s);

}  // namespace app
