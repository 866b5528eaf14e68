// sim::Body: one deformable body as the World holds it — its configuration, rest data and model,
// its state, and what it keeps between steps (sleep, two-way attachment loads). The contact
// stages read bodies only; the World's integration writes them. build_body derives the constants
// once (sim/body.cpp).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "sim/mesh/embedding.hpp"
#include "sim/mesh/geometry.hpp"
#include "sim/models/model_factory.hpp"

namespace sim {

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

// Constants derived from a body's configuration once, by build_body.
struct BodyDerived {
  Eigen::VectorXd k_diag;  // #V diagonal elastic stiffness (N/m), trace(K_ii)/3 at rest
  double rest_diag = 0;    // rest bounding-box diagonal (m), for the divergence guard
  double total_mass = 0;   // kg (with the mass of the bodies attached two way)
  bool free_body = true;   // no fixed or attached vertex
  bool all_fixed = false;
};

// Sleep: a body slower than the sleep velocity for sleep_steps, touching nothing, is not stepped.
struct BodySleep {
  bool asleep = false;
  int slow_steps = 0;
};

// Two-way attachments. On an attached body: reaction, #V×3, the force (N) its material and its
// external forces put on each attached vertex at its last step (0 elsewhere). On a target: load,
// #V×3, those forces of every body attached to it two-way, spread over their tets — applied at its
// next step (empty when none); applied: the load of its last step before it fell asleep (a sleeping
// target wakes once the load at some vertex differs from it by more than m_i·sleep_velocity/Δt).
struct BodyAttachLoads {
  MatX3 reaction, load, applied;
  MatX3 external;  // the model's external force (response + load) while both are summed
};

struct Body {
  BodyConfig cfg;
  RestData rest;
  std::shared_ptr<const MatX3i> faces;  // = rest.faces, shared with frame snapshots
  BodyDerived derived;
  std::unique_ptr<DeformableModel> model;
  BodyState state;
  BodySleep sleep;
  BodyAttachLoads attach;
  int num_vertices() const { return static_cast<int>(state.x.rows()); }
};

// A body from its configuration, after the bodies already added (`before`, whose attachment
// target gains the mass of the vertices attached two way). Damping off zeroes Rayleigh's α, β.
// Throws InputError for flags, attachments or a model that do not fit.
std::unique_ptr<Body> build_body(BodyConfig bc, const std::vector<std::unique_ptr<Body>>& before, bool damping,
                                 bool gravity, const SolverOptions& solver);

}  // namespace sim
