// sim::World: bodies, the probe, declared collision pairs and effects; one step runs
// detect → depth → penalty (stage 2) → redistribute (stages 3, 4) → integrate.
// In: a WorldConfig and bodies added once. Out per step: a StepReport (counts, feedback force,
// timings) and per-body contact sets/forces for rendering. Invariants: only declared pairs are
// tested; a fixed body, or one asleep and touching nothing, is not integrated; no NaN/Inf leaves
// a step (a NumericalError is thrown instead); forces over all bodies and the probe sum to zero.
#pragma once
#include <array>
#include <exception>
#include <memory>

#include "sim/base/parallel.hpp"
#include "sim/contact/penalty.hpp"
#include "sim/contact/probe.hpp"
#include "sim/contact/redistribute.hpp"
#include "sim/contact/response.hpp"
#include "sim/mesh/embedding.hpp"
#include "sim/models/model_factory.hpp"

namespace sim {

constexpr int kProbe = -1;

// An attached vertex bound into a tet of its target body.
using Attachment = PointEmbedding;

struct BodyConfig {
  std::string name;
  TetMesh mesh;  // rest positions in world space (validated)
  Material material;
  std::string model = "corotational";
  std::vector<uint8_t> fixed;  // #V flags, empty = none
  int attach_to = -1;          // target body of `attachments`
  std::vector<Attachment> attachments;
  // The target feels this body too: it carries the attached vertices' mass, and the forces this
  // body's material and external forces put on them reach it one step later, spread over each
  // attachment's tet (sim/METHOD.md, "Two-way attachments"). Needs the corotational model.
  // false: the target does not feel this body.
  bool attach_two_way = false;
};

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

struct StageTimes {
  double detect = 0, depth = 0, penalty = 0, stage3 = 0, stage4 = 0, integrate = 0;  // ms
  // integrate's phases, summed over the integrated bodies (sim/deformable.hpp PhaseTimes), ms.
  // Bodies stepped side by side (solver.threads > 1) can sum to more than integrate's wall time.
  PhaseTimes model;
  double contact() const { return detect + depth + penalty + stage3 + stage4; }
  double total() const { return contact() + integrate; }
  StageTimes& operator+=(const StageTimes& o);
};

struct StepReport {
  int step = 0;                     // steps done after this one
  double t = 0;                     // simulated time after the step, s
  Vec3 probe_force = Vec3::Zero();  // haptic feedback on the probe, N
  int n_colliding = 0, n_border = 0, n_stage4 = 0;
  double max_depth = 0;           // deepest penetration this step, m
  double conservation_error = 0;  // max over bodies: |ΣF after − ΣF before| / Σ|F| of redistribution
  // max over bodies: |Σx×F after − Σx×F before| / (Σ|F|·ℓ) of redistribution, ℓ the body's mean
  // edge: stages 3–4 keep the force, not its moment (sim/METHOD.md)
  double torque_error = 0;
  int momentum_capped = 0;        // bodies whose penalty impulse hit the momentum cap this step
  int n_self = 0;                 // colliding points found by self-collision (before merging)
  int depth_fallbacks = 0;        // colliding points whose close-feature depth fell back
  bool probe_tunnelling = false;  // the probe moved more than its radius this step
  int bodies_integrated = 0;
  int solver_iterations = 0;  // CG (or XPBD) iterations summed over the integrated bodies
  double max_residual = 0;    // largest relative CG residual left (0 for XPBD)
  StageTimes ms;
};

// The probe's feedback force at time t against the latest deformation (no state changes).
struct HapticSample {
  Vec3 force = Vec3::Zero();  // N, on the probe
  int n_contacts = 0;         // body vertices inside the probe
  double max_depth = 0;       // m
  double ms = 0;              // wall time of the evaluation
};

// A body's contact output of its last step (what a frame shows).
struct BodyContact {
  std::vector<int> colliding, border, stage4;  // vertex lists: colliding, border ascending; stage4 as visited
  std::vector<double> depth;                   // per colliding point (m)
  MatX3 response;                              // #V×3 total response force (N)
};

// Constants the World derives from a body's configuration once, in add_body.
struct BodyDerived {
  Eigen::VectorXd k_diag;  // #V diagonal elastic stiffness (N/m), trace(K_ii)/3 at rest
  double rest_diag = 0;    // rest bounding-box diagonal (m), for the divergence guard
  double total_mass = 0;   // kg (with the mass of the bodies attached two way)
  bool free_body = true;   // no fixed or attached vertex
  bool all_fixed = false;
};

// Probe-detection candidates (WorldConfig::probe_candidates): every vertex within `reach` of
// `centre` when built; `moved` bounds every vertex's displacement since. Valid for a probe at c
// of radius R while |c − centre| + moved + R < reach.
struct ProbeCandidates {
  std::vector<int> verts;
  Vec3 centre = Vec3::Zero();
  double reach = 0, moved = 0;
  bool valid = false;
  bool covers(const Vec3& c, double R) const { return valid && (c - centre).norm() + moved + R < reach * (1 - 1e-9); }
};

// What the World keeps of a body between steps for its own use: sleep, two-way attachment loads,
// probe candidates. Readable for tests; only the World writes it.
struct BodyScratch {
  bool asleep = false;
  int slow_steps = 0;
  // Two-way attachments. On an attached body: #V×3, the force (N) its material and its external
  // forces put on each attached vertex at its last step (0 elsewhere). On a target: #V×3, those
  // forces of every body attached to it two-way, spread over their tets — applied at its next step
  // (empty when none); load_applied: the load of its last step before it fell asleep (a sleeping
  // target wakes once the load at some vertex differs from it by more than m_i·sleep_velocity/Δt).
  MatX3 attach_reaction, attach_load, load_applied;
  MatX3 ext_scratch;  // the model's external force when an attachment load is added
  ProbeCandidates probe_cand;
};

// One body: its configuration, rest data and model, its state, its last step's contact output and
// the World's bookkeeping.
struct Body {
  BodyConfig cfg;
  RestData rest;
  std::shared_ptr<const MatX3i> faces;  // = rest.faces, shared with frame snapshots
  BodyDerived derived;
  std::unique_ptr<DeformableModel> model;
  BodyState state;
  BodyContact contact;
  BodyScratch scratch;
  int num_vertices() const { return static_cast<int>(state.x.rows()); }
};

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
  StepReport step();

  const std::vector<std::unique_ptr<Body>>& bodies() const { return bodies_; }
  // Mutable access: the caller may move vertices, so the probe candidates are dropped.
  Body& body(int i) {
    for (auto& b : bodies_) b->scratch.probe_cand.valid = false;
    return *bodies_[i];
  }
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
  struct Contact {
    int vertex, other, tet;
    Vec4 bary;
    DepthResult d;
  };
  // One direction of a declared pair that detection tests this step, in pair order: body's
  // vertices against other's tets (or the probe, other = kProbe), within region.
  struct Query {
    int body = 0, other = 0;
    bool self = false;
    Aabb region;
    std::vector<PointInTet> hits;  // stage 1: body's vertices inside other's tets
    std::vector<Contact> probe;    // stage 1 with the probe: contacts with their sphere depths
  };
  struct Integrated {
    bool stepped = false;
    int iterations = 0;
    double residual = 0;
    PhaseTimes ms;
  };
  // The stages of step(), in order (each adds its time to rep.ms).
  Vec3 advance_probe(StepReport& rep);
  void detect(StepReport& rep, const Vec3& v_probe);
  void compute_depths(StepReport& rep);
  void penalty(StepReport& rep, const Vec3& v_probe);
  void redistribute_colliding(StepReport& rep);
  void redistribute_border(StepReport& rep);
  void integrate_bodies(StepReport& rep);

  const Aabb& box_of(int i);
  Integrated integrate(Body& b, bool own_threads);
  void gather_attachment_loads();
  double stage2_forces(const Body& A, const std::vector<Contact>& cs, double dt, const Vec3& v_probe,
                       const ResponseParams& params, bool& capped);
  const MatX3& standing_force(const Body& B);  // elastic + gravity force on B's vertices now, once per step
  ResponseParams step_params() const;          // the response parameters with the scene's effects applied

  WorldConfig cfg_;
  std::vector<std::unique_ptr<Body>> bodies_;
  std::vector<std::pair<int, int>> pairs_;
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
  // Per step, reused across steps.
  std::vector<Query> queries_;
  size_t n_queries_ = 0;
  std::vector<std::vector<Contact>> contacts_;  // per body: its colliding points' contacts (stage 2 keeps one each)
  std::vector<char> touched_;                   // per body: it has a response force this step
  std::vector<Vec3> redist_before_;             // per body: Σ F over its colliding points before stage 3
  std::vector<double> redist_mag_;              // per body: Σ |F| over them
  std::vector<Vec3> redist_torque_;             // per body: Σ x×F over them before stage 3
  std::vector<Integrated> integrated_;
  std::vector<std::exception_ptr> errors_;
  SpatialHash hash_, tri_hash_;
  std::vector<int> scratch_;
  std::vector<SphereHit> sphere_hits_;
  std::vector<DepthResult> depths_;
  std::vector<MatX3> own_force_, reaction_;
  MatX3 load_scratch_;  // a target's next attachment load, while it is summed
  std::vector<MatX3> normals_;
  std::vector<char> normals_ready_, box_ready_;
  RedistScratch rscratch_;
  std::vector<int> roots_;
  std::vector<Aabb> boxes_;
  std::vector<Vec3> cf_;              // stage-2 force per contact of the body in hand
  std::vector<MatX3> standing_;       // per body: standing_force, with cancel_elastic only
  std::vector<char> standing_ready_;
  std::vector<Vec3> hold_;  // per contact of the body in hand: cancel_elastic's part of cf_
  std::vector<std::vector<std::pair<int, Vec3>>> held_;  // per body: those parts, added after stage 4
  double cancel_ramp_ = std::getenv("CR") ? std::atof(std::getenv("CR")) : 0.1;  // per body: standing_ holds this step's
};

}  // namespace sim
