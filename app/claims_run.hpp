// The pieces of `claims` (app/claims.hpp): what one configuration is and what its run measured
// (claims_run.cpp), and the report written from all of them (claims_report.cpp). Internal.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "app/analysis/metrics.hpp"
#include "app/claims.hpp"
#include "sim/base/types.hpp"

namespace app {

// One point of a method's curve: the method, the parameter swept and its value, as overrides.
struct Config {
  std::string series, method, knob, value;
  std::vector<std::string> sets;
};

struct Outcome {
  bool diverged = false;
  std::string why;
  double smooth = 0;                       // RMS jump / mean of the contact force
  double residual_mm = 0;                  // mean of the deepest penetration over the last 10 % of the run
  double peak_mm = 0;                      // deepest penetration of the run
  double torque_mean = 0, torque_max = 0;  // stages 3–4's moment change, Σ|F|·ℓ units, steps with contact
  double mean_force = 0;                   // N
  double interface_rms_mm = 0;  // body–body: the colliding points' RMS distance from their best plane at the end
  int end_colliding = 0;
  int contact_steps = 0;  // steps with a colliding point
  double force_error = NAN;  // RMS |F − F_ref| / RMS |F_ref| over the measured window (NAN: no reference)
  analysis::StepTimeStats step_ms;  // each step's wall time against Δt (as run.json's step_ms)
  // Per step: the contact surface (body–body: the pair's first body; probe: the probed body).
  std::vector<double> t, depth_mm, interface_mm, area_mm2;
  std::vector<sim::Vec3> force;
};

// The fine reference: its contact force at each of its steps, `stride` of them per scene step.
struct Reference {
  int stride = 1;
  std::vector<sim::Vec3> f;
};

// The baselines' measured limit: the sweep's first k whose force chatters, bisected.
struct Limit {
  std::string method;
  double k = 0;  // the largest k found stable (0: none in the sweep)
  Outcome at;
  bool bounded = false;  // a chattering k was found above it
};

// Everything claims measured, as the report reads it.
struct ClaimsResults {
  const sim::Scene* base = nullptr;
  double k_lim = 0;                // the baselines' stability estimate (N/m)
  std::vector<Config> cfgs;        // the sweeps, then (from first_scene) each method at the scene's settings
  size_t first_scene = 0;
  std::vector<Outcome> res;        // one per configuration
  std::vector<Limit> limits;       // linear, exponential
  Reference ref;                   // the fine reference's force
  Outcome ro;                      // and its own outcome
};

extern const char kAtScene[];
std::string sig2(double v);  // two significant digits, as a user would write a swept k ("180", "5.6")
// One run of the scene with `sets`: its force, smoothness, penetration, torque and contact surface;
// against `ref` its force error; all_forces: every step's force.
Outcome run_one(const std::string& file, const std::vector<std::string>& sets, const Reference* ref = nullptr,
                std::vector<sim::Vec3>* all_forces = nullptr);
// The body whose contact surface claims measures: a pair's first body, or the probed body.
std::string surface_body_name(const sim::Scene& s);
// claims.csv, stable_k.csv, claims.md, surface.csv and (images) the plots in `out`.
void write_claims(const ClaimsResults& r, const ClaimsOptions& opt, const std::filesystem::path& out);

}  // namespace app
