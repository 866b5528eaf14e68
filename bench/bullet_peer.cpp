// A peer side by side: the fig6 kidney (same mesh, material, fixed hilum, vertex masses) pressed
// by the fig6 probe (same radius, same scripted path) in Bullet's deformable world and in ours, in
// one process run. Out (stdout and --csv FILE): per engine the median and mean wall time per step,
// the deepest residual penetration (max over vertices of R − |x − c|, the same formula for both),
// and the force continuity (RMS step-to-step jump of the probe force / its mean).
// Built only when Debian's libbullet-dev (float64 libraries) is installed.
#include <btBulletDynamicsCommon.h>
#include <BulletSoftBody/btDeformableBodySolver.h>
#include <BulletSoftBody/btDeformableCorotatedForce.h>
#include <BulletSoftBody/btDeformableMultiBodyConstraintSolver.h>
#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>
#include <BulletSoftBody/btSoftBodyHelpers.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "sim/atomic_file.hpp"
#include "sim/deformable.hpp"
#include "sim/scene.hpp"

using namespace sim;
using Clock = std::chrono::steady_clock;

namespace {

struct Result {
  std::string engine;
  std::vector<double> ms;       // per step
  std::vector<Vec3> force;      // probe force per step
  double max_pen = 0;           // m
  double median() const {
    auto v = ms;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  }
  double mean() const {
    double s = 0;
    for (double x : ms) s += x;
    return s / ms.size();
  }
  double jump_over_mean() const {
    double j2 = 0, f = 0;
    for (size_t i = 0; i < force.size(); ++i) {
      f += force[i].norm();
      if (i) j2 += (force[i] - force[i - 1]).squaredNorm();
    }
    const double mean_f = f / force.size();
    return mean_f > 0 ? std::sqrt(j2 / (force.size() - 1)) / mean_f : 0.0;
  }
  double mean_force() const {
    double f = 0;
    for (const auto& x : force) f += x.norm();
    return f / force.size();
  }
};

double penetration(const MatX3& x, const Vec3& c, double R) {
  double m = 0;
  for (int i = 0; i < x.rows(); ++i) m = std::max(m, R - (Vec3(x.row(i).transpose()) - c).norm());
  return m;
}

// The probe path from t0 on, as a path starting at 0 (same keys, shifted: the same curve).
ProbePath shifted(const ProbePath& p, double t0) {
  std::vector<Keyframe> keys = p.keys();
  for (auto& k : keys) k.t -= t0;
  return ProbePath(keys, p.interp(), false);
}

Result run_ours(const Scene& s, const ProbePath& path, int steps) {
  World w(s.world);
  w.add_body(s.bodies[0]);
  Probe pr = *s.probe;
  pr.path = path;
  w.set_probe(pr);
  w.add_pair(0, kProbe);
  Result r;
  r.engine = "softcontact (paper)";
  for (int k = 0; k < steps; ++k) {
    const auto t0 = Clock::now();
    const StepReport rep = w.step();
    r.ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    r.force.push_back(rep.probe_force);
    r.max_pen = std::max(r.max_pen, penetration(w.bodies()[0]->state.x, w.probe_position(), pr.radius));
  }
  return r;
}

Result run_bullet(const Scene& s, const ProbePath& path, int steps, const RestData& rd) {
  const BodyConfig& b = s.bodies[0];
  const double dt = s.world.dt, R = s.probe->radius;
  // TetGen text, 0-based (CreateFromTetGenData indexes its node array directly).
  std::ostringstream node, ele;
  node.precision(17);
  node << b.mesh.V.rows() << " 3 0 0\n";
  for (int i = 0; i < b.mesh.V.rows(); ++i) node << i << " " << b.mesh.V(i, 0) << " " << b.mesh.V(i, 1) << " " << b.mesh.V(i, 2) << "\n";
  ele << b.mesh.T.rows() << " 4 0\n";
  for (int t = 0; t < b.mesh.T.rows(); ++t)
    ele << t << " " << b.mesh.T(t, 0) << " " << b.mesh.T(t, 1) << " " << b.mesh.T(t, 2) << " " << b.mesh.T(t, 3) << "\n";
  const std::string node_s = node.str(), ele_s = ele.str();

  auto* config = new btSoftBodyRigidBodyCollisionConfiguration();
  auto* dispatcher = new btCollisionDispatcher(config);
  auto* broadphase = new btDbvtBroadphase();
  auto* dsolver = new btDeformableBodySolver();
  auto* solver = new btDeformableMultiBodyConstraintSolver();
  solver->setDeformableSolver(dsolver);
  auto* world = new btDeformableMultiBodyDynamicsWorld(dispatcher, broadphase, solver, config, dsolver);
  world->setGravity(btVector3(0, 0, 0));
  world->getWorldInfo().m_gravity = btVector3(0, 0, 0);
  world->getWorldInfo().m_sparsesdf.setDefaultVoxelsz(0.005);
  world->getWorldInfo().m_sparsesdf.Reset();
  world->setImplicit(true);
  world->setLineSearch(false);

  btSoftBody* psb = btSoftBodyHelpers::CreateFromTetGenData(world->getWorldInfo(), ele_s.c_str(), nullptr, node_s.c_str(),
                                                            false, true, true);
  world->addSoftBody(psb);
  psb->getCollisionShape()->setMargin(0.0005);
  for (int i = 0; i < psb->m_nodes.size(); ++i) psb->setMass(i, b.fixed[i] ? 0.0 : rd.mass[i]);
  psb->m_cfg.kKHR = 1;  // collision hardness with kinematic objects
  psb->m_cfg.kCHR = 1;
  psb->m_cfg.kDF = b.material.friction;
  psb->m_cfg.collisions = btSoftBody::fCollision::SDF_RD | btSoftBody::fCollision::SDF_RDN;  // node contacts
  psb->setActivationState(DISABLE_DEACTIVATION);
  psb->setCollisionFlags(0);
  psb->m_sleepingThreshold = 0;
  btSoftBodyHelpers::generateBoundaryFaces(psb);
  auto* corot = new btDeformableCorotatedForce(b.material.lame_mu(), b.material.lame_lambda());
  world->addForce(psb, corot);

  auto* sphere = new btSphereShape(R);
  btTransform tr;
  tr.setIdentity();
  const Vec3 p0 = path.position(0);
  tr.setOrigin(btVector3(p0.x(), p0.y(), p0.z()));
  auto* ms = new btDefaultMotionState(tr);
  btRigidBody::btRigidBodyConstructionInfo info(0.0, ms, sphere, btVector3(0, 0, 0));
  auto* probe = new btRigidBody(info);
  probe->setCollisionFlags(probe->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
  probe->setActivationState(DISABLE_DEACTIVATION);
  probe->setFriction(s.probe->friction);
  world->addRigidBody(probe);

  Result r;
  r.engine = "Bullet 3.24 deformable";
  MatX3 x(psb->m_nodes.size(), 3), v = MatX3::Zero(psb->m_nodes.size(), 3), v_prev = v, fel;
  auto elastic = make_model("corotational", b.mesh, rd, b.material, s.world.solver);
  for (int k = 0; k < steps; ++k) {
    const Vec3 c = path.position((k + 1) * dt);
    tr.setOrigin(btVector3(c.x(), c.y(), c.z()));
    ms->setWorldTransform(tr);
    const auto t0 = Clock::now();
    world->stepSimulation(dt, 0);
    r.ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    for (int i = 0; i < psb->m_nodes.size(); ++i) {
      const btVector3& q = psb->m_nodes[i].m_x;
      x(i, 0) = q.x(), x(i, 1) = q.y(), x(i, 2) = q.z();
      const btVector3& u = psb->m_nodes[i].m_v;
      v(i, 0) = u.x(), v(i, 1) = u.y(), v(i, 2) = u.z();
    }
    // Probe force. Bullet's implicit solve does not expose its contact impulses after the step
    // (the constraints' accumulated Δv reads zero), so the force is recovered from the contact
    // nodes' balance: what the probe feels is the body's elastic force at the nodes it touches
    // minus their inertia, f = Σ_c (f_el,c(x) − m_c (v_c⁺ − v_c)/Δt). f_el uses our co-rotational
    // linear model with the same material (Bullet's corotated model agrees to first order in strain).
    Vec3 f = Vec3::Zero();
    if (psb->m_nodeRigidContacts.size() > 0) {
      elastic->elastic_forces(x, fel);
      for (int j = 0; j < psb->m_nodeRigidContacts.size(); ++j) {
        const int i = static_cast<int>(psb->m_nodeRigidContacts[j].m_node - &psb->m_nodes[0]);
        if (i < 0 || i >= psb->m_nodes.size() || b.fixed[i]) continue;
        f += Vec3(fel.row(i).transpose()) - rd.mass[i] * Vec3((v.row(i) - v_prev.row(i)).transpose()) / dt;
      }
    }
    v_prev = v;
    r.force.push_back(f);
    if (!x.allFinite()) {
      std::fprintf(stderr, "bullet: non-finite node positions at step %d\n", k);
      break;
    }
    r.max_pen = std::max(r.max_pen, penetration(x, c, R));
  }
  world->removeRigidBody(probe);
  delete probe;
  delete ms;
  delete sphere;
  world->removeSoftBody(psb);
  delete psb;
  delete corot;
  delete world;
  delete solver;
  delete dsolver;
  delete broadphase;
  delete dispatcher;
  delete config;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig6_kidney_probe.json", csv;
  double t0 = 1.2, duration = 0.6;  // the probe's press on the kidney
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    else if (!std::strcmp(argv[i], "--duration") && i + 1 < argc) duration = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--scene") && i + 1 < argc) scene = argv[++i];
    else {
      std::fprintf(stderr, "usage: %s [--scene FILE] [--duration S] [--csv FILE]\n", argv[0]);
      return 2;
    }
  }
  try {
    const Scene s = load_scene(scene);
    if (!s.probe) throw InputError(scene + ": expected a probe");
    const int steps = std::max(1, static_cast<int>(std::lround(duration / s.world.dt)));
    const ProbePath path = shifted(s.probe->path, t0);
    const RestData rd = compute_rest_data(s.bodies[0].mesh, s.bodies[0].material.density);
    std::printf("%s: body '%s' (%ld tets, %ld vertices), probe r = %.1f mm, %d steps of %.1f ms from t = %.2f s\n",
                scene.c_str(), s.bodies[0].name.c_str(), static_cast<long>(s.bodies[0].mesh.T.rows()),
                static_cast<long>(s.bodies[0].mesh.V.rows()), s.probe->radius * 1e3, steps, s.world.dt * 1e3, t0);
    const Result ours = run_ours(s, path, steps);
    const Result bullet = run_bullet(s, path, steps, rd);
    std::ostringstream o;
    o << "engine,median_ms_step,mean_ms_step,max_penetration_m,mean_force_N,force_jump_over_mean\n";
    for (const Result* r : {&ours, &bullet}) {
      std::printf("%-24s median %7.3f ms/step, mean %7.3f, max penetration %.3f mm, mean |F| %.4f N, RMS jump / mean %.3f\n",
                  r->engine.c_str(), r->median(), r->mean(), r->max_pen * 1e3, r->mean_force(), r->jump_over_mean());
      char b[256];
      std::snprintf(b, sizeof b, "%s,%.6g,%.6g,%.6g,%.6g,%.6g\n", r->engine.c_str(), r->median(), r->mean(), r->max_pen,
                    r->mean_force(), r->jump_over_mean());
      o << b;
    }
    std::printf("ratio Bullet / softcontact: median step %.2f, mean step %.2f, max penetration %.2f\n",
                bullet.median() / ours.median(), bullet.mean() / ours.mean(), bullet.max_pen / std::max(ours.max_pen, 1e-12));
    if (!csv.empty()) write_file_atomic(csv, o.str());
  } catch (const InputError& e) {
    std::fprintf(stderr, "bullet_peer: %s\n", e.what());
    return 2;
  }
  return 0;
}
