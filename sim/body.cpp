#include "sim/body.hpp"

#include <algorithm>

namespace sim {

namespace {
void check_attachments(BodyConfig& bc, const std::vector<std::unique_ptr<Body>>& before, int nv) {
  const int idx = static_cast<int>(before.size());
  if (!bc.attachments.empty()) {
    if (bc.attach_to < 0 || bc.attach_to >= idx)
      throw InputError(bc.name + ": attachments: expected a target body added before this one");
    for (auto& a : bc.attachments) {
      if (a.vertex < 0 || a.vertex >= nv || a.tet < 0 || a.tet >= before[bc.attach_to]->cfg.mesh.T.rows())
        throw InputError(bc.name + ": attachments: expected vertex and tet indices in range");
      bc.fixed[a.vertex] = 1;
    }
    if (bc.attach_two_way && bc.model != "corotational")
      throw InputError(bc.name + ": attach.two_way: expected the corotational model (XPBD reports no reactions)");
  } else if (bc.attach_two_way) {
    throw InputError(bc.name + ": attach.two_way: expected attachments");
  }
}

// The attached vertices move with the target, so the target carries their mass (and with it
// their inertia and weight), spread over each attachment's tet by its barycentric weights
// (clamped at 0 and renormalised: a vertex bound just outside its tet has one slightly < 0).
// The target's model reads its masses from target.rest (it holds a reference) at every step.
void lend_mass_to_target(Body& b, Body& target) {
  b.attach.reaction = MatX3::Zero(b.num_vertices(), 3);
  if (target.attach.load.size() == 0) target.attach.load = target.attach.applied = MatX3::Zero(target.num_vertices(), 3);
  for (const Attachment& a : b.cfg.attachments) {
    const Vec4 w = a.bary.cwiseMax(0.0);
    const double m = b.rest.mass[a.vertex];
    for (int k = 0; k < 4; ++k) target.rest.mass[target.cfg.mesh.T(a.tet, k)] += m * w[k] / w.sum();
    target.derived.total_mass += m;
  }
}
}  // namespace

std::unique_ptr<Body> build_body(BodyConfig bc, const std::vector<std::unique_ptr<Body>>& before, bool damping,
                                 bool gravity, const SolverOptions& solver) {
  auto b = std::make_unique<Body>();
  const int nv = static_cast<int>(bc.mesh.V.rows());
  if (!bc.fixed.empty() && static_cast<int>(bc.fixed.size()) != nv)
    throw InputError(bc.name + ": expected one fixed flag per vertex");
  if (bc.fixed.empty()) bc.fixed.assign(nv, 0);
  check_attachments(bc, before, nv);
  Material mat = bc.material;
  if (!damping) mat.rayleigh_alpha = mat.rayleigh_beta = 0;
  b->rest = compute_rest_data(bc.mesh, mat.density);
  b->faces = std::make_shared<const MatX3i>(b->rest.faces);
  b->derived.k_diag = Eigen::VectorXd::Zero(nv);
  for (int t = 0; t < bc.mesh.T.rows(); ++t) {
    const std::array<Vec3, 4>& g = b->rest.grads[t];
    for (int a = 0; a < 4; ++a)
      b->derived.k_diag[bc.mesh.T(t, a)] +=
          b->rest.volume[t] * g[a].squaredNorm() * (mat.lame_lambda() + 4 * mat.lame_mu()) / 3.0;
  }
  const Aabb bb = bounds(bc.mesh.V);
  b->derived.rest_diag = (bb.hi - bb.lo).norm();
  b->state.x = bc.mesh.V;
  b->state.v = MatX3::Zero(nv, 3);
  b->cfg = std::move(bc);
  b->model = make_model(b->cfg.model, b->cfg.mesh, b->rest, mat, solver);
  if (b->cfg.attach_two_way) lend_mass_to_target(*b, *before[b->cfg.attach_to]);
  b->derived.total_mass = b->rest.mass.sum();
  const auto& fixed = b->cfg.fixed;
  b->derived.free_body = std::none_of(fixed.begin(), fixed.end(), [](uint8_t f) { return f != 0; });
  b->derived.all_fixed = std::all_of(fixed.begin(), fixed.end(), [](uint8_t f) { return f != 0; });
  // A body starts in its rest shape at rest: with no gravity that is an equilibrium.
  b->sleep.asleep = !gravity;
  return b;
}

}  // namespace sim
