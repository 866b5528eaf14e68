// A peer side by side: the fig6 kidney (same mesh, material, fixed hilum, vertex masses) pressed
// by the fig6 probe (same radius, same scripted path) in Bullet's deformable world and in ours, in
// one process run. Out (stdout and --csv FILE): per engine the median and mean wall time per step,
// the deepest residual penetration (max over vertices of R − |x − c|, the same formula for both),
// and the force continuity (RMS step-to-step jump of the probe force / its mean).
// Built only when Debian's libbullet-dev (float64 libraries) is installed.
#include <BulletSoftBody/btDeformableBodySolver.h>
#include <BulletSoftBody/btDeformableCorotatedForce.h>
#include <BulletSoftBody/btDeformableMultiBodyConstraintSolver.h>
#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>
#include <BulletSoftBody/btSoftBodyHelpers.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "app/analysis/metrics.hpp"
#include "sim/io/atomic_file.hpp"
#include "sim/models/model_factory.hpp"
#include "sim/io/scene.hpp"

using namespace sim;
using namespace analysis;
using Clock = std::chrono::steady_clock;

namespace {

struct Result {
  std::string engine;
  std::vector<double> ms;   // per step
  std::vector<Vec3> force;  // probe force per step
  double max_pen = 0;       // m
  double median() const { return analysis::median(ms); }
  double mean() const {
    double s = 0;
    for (double x : ms) s += x;
    return ms.empty() ? 0.0 : s / ms.size();
  }
  double mean_force() const { return force_continuity(force).mean_force; }
  double jump_over_mean() const {
    const Continuity c = force_continuity(force);
    return c.mean_force > 0 ? c.rms_jump / c.mean_force : 0.0;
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

// Each engine advances one step at a time; main() alternates them step by step, so a noisy
// neighbour on a shared machine slows both alike (whole runs one after the other give
// ratios that vary from one invocation to the next).
class Ours {
 public:
  Ours(const Scene& s, const ProbePath& path) : w_(s.world), radius_(s.probe->radius) {
    w_.add_body(s.bodies[0]);
    Probe pr = *s.probe;
    pr.path = path;
    w_.set_probe(pr);
    w_.add_pair(0, kProbe);
    r.engine = "softcontact (paper)";
  }
  void step() {
    const auto t0 = Clock::now();
    const StepReport rep = w_.step();
    r.ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    r.force.push_back(rep.probe_force);
    r.max_pen = std::max(r.max_pen, penetration(w_.bodies()[0]->state.x, w_.probe_position(), radius_));
  }
  Result r;

 private:
  World w_;
  double radius_;
};

class Bullet {
 public:
  Bullet(const Scene& s, const ProbePath& path, const RestData& rd)
      : b_(s.bodies[0]), rd_(rd), path_(path), dt_(s.world.dt), R_(s.probe->radius) {
    const BodyConfig& b = b_;
    const double R = R_;
    // TetGen text, 0-based (CreateFromTetGenData indexes its node array directly).
    std::ostringstream node, ele;
    node.precision(17);
    node << b.mesh.V.rows() << " 3 0 0\n";
    for (int i = 0; i < b.mesh.V.rows(); ++i)
      node << i << " " << b.mesh.V(i, 0) << " " << b.mesh.V(i, 1) << " " << b.mesh.V(i, 2) << "\n";
    ele << b.mesh.T.rows() << " 4 0\n";
    for (int t = 0; t < b.mesh.T.rows(); ++t)
      ele << t << " " << b.mesh.T(t, 0) << " " << b.mesh.T(t, 1) << " " << b.mesh.T(t, 2) << " " << b.mesh.T(t, 3)
          << "\n";
    const std::string node_s = node.str(), ele_s = ele.str();

    config = new btSoftBodyRigidBodyCollisionConfiguration();
    dispatcher = new btCollisionDispatcher(config);
    broadphase = new btDbvtBroadphase();
    dsolver = new btDeformableBodySolver();
    solver = new btDeformableMultiBodyConstraintSolver();
    solver->setDeformableSolver(dsolver);
    world = new btDeformableMultiBodyDynamicsWorld(dispatcher, broadphase, solver, config, dsolver);
    world->setGravity(btVector3(0, 0, 0));
    world->getWorldInfo().m_gravity = btVector3(0, 0, 0);
    world->getWorldInfo().m_sparsesdf.setDefaultVoxelsz(0.005);
    world->getWorldInfo().m_sparsesdf.Reset();
    world->setImplicit(true);
    world->setLineSearch(false);

    psb = btSoftBodyHelpers::CreateFromTetGenData(world->getWorldInfo(), ele_s.c_str(), nullptr, node_s.c_str(), false,
                                                  true, true);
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
    corot = new btDeformableCorotatedForce(b.material.lame_mu(), b.material.lame_lambda());
    world->addForce(psb, corot);

    sphere = new btSphereShape(R);
    tr.setIdentity();
    const Vec3 p0 = path_.position(0);
    tr.setOrigin(btVector3(p0.x(), p0.y(), p0.z()));
    ms = new btDefaultMotionState(tr);
    btRigidBody::btRigidBodyConstructionInfo info(0.0, ms, sphere, btVector3(0, 0, 0));
    probe = new btRigidBody(info);
    probe->setCollisionFlags(probe->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    probe->setActivationState(DISABLE_DEACTIVATION);
    probe->setFriction(s.probe->friction);
    world->addRigidBody(probe);

    r.engine = "Bullet 3.24 deformable";
    x.resize(psb->m_nodes.size(), 3);
    v = MatX3::Zero(psb->m_nodes.size(), 3);
    v_prev = v;
    elastic = make_model("corotational", b.mesh, rd, b.material, s.world.solver);
  }
  // Returns false once Bullet's state is non-finite.
  bool step(int k) {
    const BodyConfig& b = b_;
    const auto& rd = rd_;
    const double dt = dt_, R = R_;
    const Vec3 c = path_.position((k + 1) * dt);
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
      return false;
    }
    r.max_pen = std::max(r.max_pen, penetration(x, c, R));
    return true;
  }
  ~Bullet() {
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
  }
  Bullet(const Bullet&) = delete;
  Bullet& operator=(const Bullet&) = delete;
  Result r;

 private:
  const BodyConfig& b_;
  const RestData& rd_;
  ProbePath path_;
  double dt_, R_;
  btSoftBodyRigidBodyCollisionConfiguration* config = nullptr;
  btCollisionDispatcher* dispatcher = nullptr;
  btDbvtBroadphase* broadphase = nullptr;
  btDeformableBodySolver* dsolver = nullptr;
  btDeformableMultiBodyConstraintSolver* solver = nullptr;
  btDeformableMultiBodyDynamicsWorld* world = nullptr;
  btSoftBody* psb = nullptr;
  btDeformableCorotatedForce* corot = nullptr;
  btSphereShape* sphere = nullptr;
  btTransform tr;
  btDefaultMotionState* ms = nullptr;
  btRigidBody* probe = nullptr;
  MatX3 x, v, v_prev, fel;
  std::unique_ptr<DeformableModel> elastic;
};

}  // namespace

int main(int argc, char** argv) {
  std::string scene = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig6_kidney_probe.json", csv;
  std::vector<std::string> overrides;
  double t0 = 1.2, duration = 0.6;  // the probe's press on the kidney
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    else if (!std::strcmp(argv[i], "--duration") && i + 1 < argc) duration = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--scene") && i + 1 < argc) scene = argv[++i];
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc)  // ours only; Bullet's step is single-threaded
      overrides.push_back(std::string("/simulation/solver/threads=") + argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s [--scene FILE] [--duration S] [--threads N] [--csv FILE]\n", argv[0]);
      return 2;
    }
  }
  try {
    const Scene s = load_scene(scene, overrides);
    if (!s.probe) throw InputError(scene + ": expected a probe");
    const int steps = std::max(1, static_cast<int>(std::lround(duration / s.world.dt)));
    const ProbePath path = shifted(s.probe->path, t0);
    const RestData rd = compute_rest_data(s.bodies[0].mesh, s.bodies[0].material.density);
    std::printf("%s: body '%s' (%ld tets, %ld vertices), probe r = %.1f mm, %d steps of %.1f ms from t = %.2f s\n",
                scene.c_str(), s.bodies[0].name.c_str(), static_cast<long>(s.bodies[0].mesh.T.rows()),
                static_cast<long>(s.bodies[0].mesh.V.rows()), s.probe->radius * 1e3, steps, s.world.dt * 1e3, t0);
    Ours o_engine(s, path);
    Bullet b_engine(s, path, rd);
    bool bullet_ok = true;
    for (int k = 0; k < steps; ++k) {  // alternating, step by step (see Ours)
      o_engine.step();
      if (bullet_ok) bullet_ok = b_engine.step(k);
    }
    const Result& ours = o_engine.r;
    const Result& bullet = b_engine.r;
    std::ostringstream o;
    o << "engine,median_ms_step,mean_ms_step,max_penetration_m,mean_force_N,force_jump_over_mean\n";
    for (const Result* r : {&ours, &bullet}) {
      std::printf(
          "%-24s median %7.3f ms/step, mean %7.3f, max penetration %.3f mm, mean |F| %.4f N, RMS jump / mean %.3f\n",
          r->engine.c_str(), r->median(), r->mean(), r->max_pen * 1e3, r->mean_force(), r->jump_over_mean());
      char b[256];
      std::snprintf(b, sizeof b, "%s,%.6g,%.6g,%.6g,%.6g,%.6g\n", r->engine.c_str(), r->median(), r->mean(), r->max_pen,
                    r->mean_force(), r->jump_over_mean());
      o << b;
    }
    std::printf("ratio Bullet / softcontact: median step %.2f, mean step %.2f, max penetration %.2f\n",
                bullet.median() / ours.median(), bullet.mean() / ours.mean(),
                bullet.max_pen / std::max(ours.max_pen, 1e-12));
    if (!csv.empty()) write_file_atomic(csv, o.str());
  } catch (const InputError& e) {
    std::fprintf(stderr, "bullet_peer: %s\n", e.what());
    return 2;
  }
  return 0;
}
