// sim::World: bodies, the probe, declared collision pairs and effects; one step runs
// detect → depth → penalty (stage 2) → redistribute (stages 3, 4) → integrate.
// In: a WorldConfig and bodies added once. Out per step: a StepReport (counts, feedback force,
// timings) and per-body contact sets/forces for rendering. Invariants: only declared pairs (and,
// with effects.self_collision, each body not wholly fixed against itself) are tested; a fixed
// body, or one asleep and touching nothing, is not integrated; no NaN/Inf leaves a step (a
// NumericalError is thrown instead); forces over all bodies and the probe sum to zero.
// The stages' state lives in sim/contact/contact_state.hpp, the integration's in
// sim/integration_state.hpp: this class holds set-up and orchestration only.
#pragma once
#include <memory>

#include "sim/base/parallel.hpp"
#include "sim/body.hpp"
#include "sim/contact/step.hpp"
#include "sim/integration_state.hpp"
#include "sim/step_report.hpp"
#include "sim/world_config.hpp"

namespace sim {

class World {
 public:
  explicit World(WorldConfig cfg);
  int add_body(BodyConfig b);  // throws InputError
  void set_probe(Probe p);     // also mid-run: the probe jumps to p.path at the current time
  // Drives the probe from outside (a script, a haptic device) instead of its path, from the next
  // step on: that step moves it to `position` (m) with `velocity` (m/s), the v_j of eq. (1); a step
  // without a new call leaves it where it is, at rest. set_probe() returns it to a path. Throws
  // InputError without a probe or for a non-finite argument.
  void drive_probe(const Vec3& position, const Vec3& velocity);
  bool probe_driven() const { return probe_driven_; }
  void add_pair(int a, int b);  // b = kProbe for the probe, b = a for self-collision; throws InputError
  // The pairs a step tests: the declared ones in order, then, with effects.self_collision, each
  // body that is not wholly fixed against itself (unless declared).
  const std::vector<std::pair<int, int>>& tested_pairs() const { return tested_; }
  StepReport step();

  const std::vector<std::unique_ptr<Body>>& bodies() const { return bodies_; }
  // Mutable access: the caller may move vertices, so the probe candidates are dropped.
  Body& body(int i);
  // Body i's contact output of the last step: its colliding, border and stage-4 points, depths and
  // response force (what a frame shows).
  const BodyContact& contact(int i) const { return contact_.bodies[i].out; }
  const ProbeCandidates& probe_candidates(int i) const { return contact_.bodies[i].probe_candidates; }
  const WorldConfig& config() const { return cfg_; }
  bool has_probe() const { return has_probe_; }
  const Probe& probe() const { return probe_; }
  Vec3 probe_position() const { return probe_pos_; }
  double time() const { return t_; }
  int steps() const { return step_; }
  uint64_t state_hash() const;  // FNV-1a over t and every body's x and v bits
  // The decoupled haptic loop: stage 1 (probe pairs) and stage 2 with the probe at path(t) against
  // the bodies as the last step left them; stages 3–4 conserve the total, so this is the force a
  // full step would report for the same state and probe position (World.HapticFeedback… tests).
  HapticSample probe_feedback(double t);

 private:
  Vec3 advance_probe(StepReport& rep);
  ContactInputs contact_inputs(const Vec3& v_probe) const;
  void update_tested_pairs();
  void integrate_bodies(StepReport& rep);
  BodyStepResult integrate(int i, bool own_threads);
  void gather_attachment_loads();

  WorldConfig cfg_;
  std::vector<std::unique_ptr<Body>> bodies_;
  std::vector<std::pair<int, int>> pairs_, tested_;
  Probe probe_;
  bool has_probe_ = false;
  Vec3 probe_pos_ = Vec3::Zero(), probe_prev_ = Vec3::Zero();
  bool probe_driven_ = false, drive_pending_ = false;
  Vec3 drive_pos_ = Vec3::Zero(), drive_vel_ = Vec3::Zero();
  double t_ = 0;
  int step_ = 0;
  // Integration levels: a body one level after its attachment target; the bodies of one level
  // are independent and, with solver.threads > 1, step side by side (each single-threaded).
  std::vector<std::vector<int>> levels_;
  std::vector<size_t> body_level_;
  std::unique_ptr<ThreadPool> body_pool_;
  ContactState contact_;          // stages 1–4, indexed by body
  HapticState haptic_;            // the haptic loop's own buffers
  IntegrationState integration_;  // the models' step, indexed by body
};

}  // namespace sim
