// What one World::step reports: the contact counts, the feedback force, the checks of the stages
// and the wall time of each. The scalar fields are listed once, in SOFTCONTACT_STEP_FIELDS, and
// every face that writes a report (forces.csv's columns, run.json's "step_report" summary, the
// Python module's dict) expands that list, so a field cannot reach one and not the others.
#pragma once
#include "sim/base/types.hpp"
#include "sim/models/deformable.hpp"

namespace sim {

// X(type, name, summary, doc): summary is how run.json sums the field over a run — Max (largest
// step), Sum (over the steps) or Last (the last step's).
#define SOFTCONTACT_STEP_FIELDS(X)                                                                              \
  X(int, n_colliding, Last, "colliding points (all bodies)")                                                   \
  X(int, n_border, Last, "border points: colliding points with a non-colliding neighbour")                     \
  X(int, n_stage4, Last, "non-colliding points that stage 4 reached")                                          \
  X(double, max_depth, Max, "deepest penetration, m")                                                          \
  X(double, conservation_error, Max, "max over bodies |sum F after - sum F before| / sum |F| of stages 3-4")   \
  X(double, torque_error, Max, "max over bodies: stages 3-4's change of the moment / (sum |F| x mean edge)")   \
  X(int, momentum_capped, Sum, "bodies whose penalty impulse hit the momentum cap")                            \
  X(int, n_self, Sum, "colliding points found by self-collision (before merging)")                             \
  X(int, depth_fallbacks, Sum, "colliding points whose close-feature depth fell back")                         \
  X(bool, probe_tunnelling, Sum, "the probe moved more than its radius in the step")                           \
  X(int, bodies_integrated, Max, "bodies the models stepped")                                                  \
  X(int, solver_iterations, Sum, "CG (or XPBD) iterations summed over the integrated bodies")                  \
  X(double, max_residual, Max, "largest relative CG residual left (0 for XPBD)")

// The stages' wall times, ms, listed once like the report's fields: X(name).
#define SOFTCONTACT_STAGE_TIMES(X) X(detect) X(depth) X(penalty) X(stage3) X(stage4) X(integrate)

struct StageTimes {
#define SOFTCONTACT_TIME_MEMBER(name) double name = 0;
  SOFTCONTACT_STAGE_TIMES(SOFTCONTACT_TIME_MEMBER)
#undef SOFTCONTACT_TIME_MEMBER
  // integrate's phases, summed over the integrated bodies (sim/models/deformable.hpp PhaseTimes),
  // ms. Bodies stepped side by side (solver.threads > 1) can sum to more than integrate's wall time.
  PhaseTimes model;
  double contact() const { return detect + depth + penalty + stage3 + stage4; }
  double total() const { return contact() + integrate; }
  StageTimes& operator+=(const StageTimes& o);
};

struct StepReport {
  int step = 0;                     // steps done after this one
  double t = 0;                     // simulated time after the step, s
  Vec3 probe_force = Vec3::Zero();  // haptic feedback on the probe, N
#define SOFTCONTACT_REPORT_MEMBER(type, name, summary, doc) type name = 0;
  SOFTCONTACT_STEP_FIELDS(SOFTCONTACT_REPORT_MEMBER)
#undef SOFTCONTACT_REPORT_MEMBER
  StageTimes ms;
  double wall_ms = 0;  // the whole step's wall time, ms (stages, probe, bookkeeping): its deadline is Δt
};

// The field names in list order (what forces.csv's header and run.json's summary carry).
inline constexpr const char* kStepFieldNames[] = {
#define SOFTCONTACT_REPORT_NAME(type, name, summary, doc) #name,
    SOFTCONTACT_STEP_FIELDS(SOFTCONTACT_REPORT_NAME)
#undef SOFTCONTACT_REPORT_NAME
};

// A run's reports summed field by field, each as its list entry says (run.json's "step_report").
struct StepSummary {
#define SOFTCONTACT_SUMMARY_MEMBER(type, name, summary, doc) double name = 0;
  SOFTCONTACT_STEP_FIELDS(SOFTCONTACT_SUMMARY_MEMBER)
#undef SOFTCONTACT_SUMMARY_MEMBER
  void add(const StepReport& r);
};

}  // namespace sim
