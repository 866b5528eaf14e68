#include "claims.hpp"

#include <atomic>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <functional>
#include <thread>

#include "app/analysis/metrics.hpp"
#include "app/claims_run.hpp"
#include "app/report.hpp"
#include "app/run_support.hpp"
#include "app/runner.hpp"
#include "app/scene_load.hpp"

namespace app {

namespace fs = std::filesystem;

namespace {

// Each method over its own parameter; the scene's own setting is a point of every curve. Then,
// from first_scene on, each method at the scene's own settings, for the contact surface over time.
std::vector<Config> make_configs(const std::vector<std::string>& base_sets, double k_lim, size_t& first_scene) {
  std::vector<Config> cfgs;
  auto add = [&](const std::string& series, const std::string& method, const std::string& knob,
                 const std::string& value, const std::string& ptr, std::vector<std::string> extra = {}) {
    Config c{series, method, knob, value, base_sets};
    c.sets.push_back("/simulation/method=\"" + method + "\"");
    if (!ptr.empty()) c.sets.push_back(ptr + "=" + value);
    c.sets.insert(c.sets.end(), extra.begin(), extra.end());
    cfgs.push_back(std::move(c));
  };
  const std::string cancel = "/simulation/response/cancel_elastic=true",
                    moment = "/simulation/response/torque_correction=true";
  for (const char* m : {"linear", "exponential"})
    for (double f : {0.5, 1.0, 2.0, 4.0, 8.0, 16.0})
      add(m, m, "k (N/m)", sig2(f * k_lim), "/simulation/response/stiffness");
  for (double ns : {1.0, 2.0, 5.0, 10.0})
    add("intersected", "intersected", "n_s", num(ns), "/simulation/response/depth_steps");
  for (double l : {0.25, 0.5, 0.75}) add("paper: λ", "paper", "λ", num(l), "/simulation/response/attenuation");
  for (double mu : {0.1, 0.3, 0.6}) add("paper: μ", "paper", "μ", num(mu), "/simulation/response/mu");
  for (double r : {0.0, 0.1, 0.3})
    add("paper: share ramp", "paper", "share_ramp", num(r), "/simulation/response/share_ramp");
  // The variants: stage 2 cancelling the standing elastic force, stages 3–4 keeping the moment.
  for (double ns : {1.0, 2.0, 5.0})
    add("intersected+cancel", "intersected", "n_s", num(ns), "/simulation/response/depth_steps", {cancel});
  for (double l : {0.25, 0.5, 0.75})
    add("paper+cancel: λ", "paper", "λ", num(l), "/simulation/response/attenuation", {cancel});
  for (double l : {0.25, 0.5, 0.75})
    add("paper+moment: λ", "paper", "λ", num(l), "/simulation/response/attenuation", {moment});
  // Each method at the scene's own settings, for the contact surface over time.
  first_scene = cfgs.size();
  for (const char* m : {"paper", "intersected", "linear", "exponential"}) add(kAtScene, m, "method", m, "");
  add(kAtScene, "paper", "method", "paper+cancel", "", {cancel});
  add(kAtScene, "intersected", "method", "intersected+cancel", "", {cancel});
  add(kAtScene, "paper", "method", "paper+moment", "", {moment});
  return cfgs;
}

// The fine reference for the force error: the momentum penalty closest to a hard contact that
// the tool has (cancelled, n_s = 1), at a quarter of the scene's Δt.
void run_reference(const ClaimsOptions& opt, const sim::Scene& base, const std::vector<std::string>& base_sets,
                   ClaimsResults& r) {
  Reference& ref = r.ref;
  ref.stride = 4;
  std::vector<std::string> sets = base_sets;
  for (const char* kv : {"/simulation/method=\"intersected\"", "/simulation/response/depth_steps=1",
                         "/simulation/response/cancel_elastic=true"})
    sets.push_back(kv);
  sets.push_back("/simulation/dt=" + num(base.world.dt / ref.stride));
  if (!opt.quiet) std::cerr << "softcontact claims: the fine reference (Δt / " << ref.stride << ")\n";
  r.ro = run_one(opt.scene, sets, nullptr, &ref.f);
  if (r.ro.diverged) throw sim::NumericalError("claims: the fine reference diverged: " + r.ro.why);
  // Every claim is about contact: a window without any would report smoothness 0 and depth 0.
  if (r.ro.contact_steps == 0)
    throw sim::InputError(opt.scene + ": nothing collides in the " + num(base.duration) +
                          " s claims measures; claims needs contact (a longer --duration, or a scene whose bodies meet)");
}

// Every configuration, two at a time (each run is single-threaded and deterministic; the results
// do not depend on it).
std::vector<Outcome> run_sweep(const ClaimsOptions& opt, const std::vector<Config>& cfgs, const Reference& ref) {
  std::vector<Outcome> res(cfgs.size());
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex io;
  size_t done = 0;  // under io: runs finished, for the progress lines (two run at once, so out of order)
  // A configuration that throws (bad input, an output error) stops both loops; the thread is
  // joined before its error, or the caller's, is rethrown.
  auto worker = [&](std::exception_ptr& error) {
    try {
      for (size_t i; !failed && (i = next++) < cfgs.size() && !interrupted();) {
        res[i] = run_one(opt.scene, cfgs[i].sets, &ref);
        if (!opt.quiet) {
          std::lock_guard<std::mutex> lk(io);
          std::cerr << "softcontact claims: [" << ++done << "/" << cfgs.size() << "] run " << i + 1 << ": "
                    << cfgs[i].method << " " << cfgs[i].knob << " = " << cfgs[i].value
                    << (res[i].diverged ? ": diverged" : "") << "\n";
        }
      }
    } catch (...) {
      error = std::current_exception();
      failed = true;
    }
  };
  std::exception_ptr mine, theirs;
  std::thread t(worker, std::ref(theirs));
  worker(mine);
  t.join();
  if (mine) std::rethrow_exception(mine);
  if (theirs) std::rethrow_exception(theirs);
  return res;
}

// The baselines' measured limit: the sweep's first k whose force chatters (diverges, or its RMS
// jump / mean exceeds both 0.05 and 5× the smoothest smaller k's), bisected in log k three times.
std::vector<Limit> find_limits(const ClaimsOptions& opt, const std::vector<std::string>& base_sets,
                               const ClaimsResults& r) {
  std::vector<Limit> limits;
  for (const char* m : {"linear", "exponential"}) {
    Limit L;
    L.method = m;
    double best = INFINITY;
    auto chatters = [&](const Outcome& o) { return o.diverged || (o.smooth > 5 * best && o.smooth > 0.05); };
    double k_hi = 0;
    for (size_t i = 0; i < r.first_scene && !interrupted(); ++i) {
      if (r.cfgs[i].method != m) continue;
      if (chatters(r.res[i])) {
        k_hi = std::stod(r.cfgs[i].value);
        break;
      }
      best = std::min(best, r.res[i].smooth);
      L.k = std::stod(r.cfgs[i].value), L.at = r.res[i];
    }
    if (k_hi > 0 && L.k > 0) {
      L.bounded = true;
      for (int it = 0; it < 3 && !interrupted(); ++it) {
        const double k = std::stod(sig2(std::sqrt(L.k * k_hi)));
        std::vector<std::string> sets = base_sets;
        sets.push_back(std::string("/simulation/method=\"") + m + "\"");
        sets.push_back("/simulation/response/stiffness=" + num(k));
        const Outcome o = run_one(opt.scene, sets);
        if (chatters(o)) k_hi = k;
        else L.k = k, L.at = o;
        if (!opt.quiet)
          std::cerr << "softcontact claims: " << m << "'s stable k, bisection " << it + 1 << "/3: " << sig2(k)
                    << " N/m " << (chatters(o) ? "chatters" : "stable") << "\n";
      }
    }
    limits.push_back(L);
  }
  return limits;
}

}  // namespace

double baseline_stiffness_limit(const sim::Scene& s) {
  const sim::World w = sim::build_world(s);
  std::vector<char> collides(s.bodies.size(), 0);
  for (const auto& [a, b] : s.pairs) {
    collides[a] = 1;
    if (b != sim::kProbe) collides[b] = 1;
  }
  const double dt = s.world.dt;
  std::vector<double> m;
  for (size_t i = 0; i < s.bodies.size(); ++i) {
    if (!collides[i]) continue;
    const sim::Body& B = *w.bodies()[i];
    for (int v : B.rest.surface_verts)
      if (B.cfg.fixed.empty() || !B.cfg.fixed[v]) m.push_back(B.rest.mass[v]);
  }
  return m.empty() ? 0 : 4 * analysis::median(m) / (dt * dt);
}
int run_claims(const ClaimsOptions& opt) {
  std::vector<std::string> base_sets = opt.sets;
  if (opt.duration > 0) base_sets.push_back("/simulation/duration=" + num(opt.duration));
  const sim::Scene base = app::load_scene(opt.scene, base_sets);
  if (base.pairs.empty() || (!base.probe && pair_bodies(base).empty()))
    throw sim::InputError(opt.scene + ": /simulation/pairs: expected a probe pair or a body–body pair (claims "
                                      "measures a contact force)");
  ClaimsResults r;
  r.base = &base;
  r.k_lim = baseline_stiffness_limit(base);
  if (!(r.k_lim > 0))
    throw sim::InputError(opt.scene + ": /simulation/pairs: expected a colliding body with free surface vertices "
                                      "(the baselines' stiffness is sized by their mass)");
  r.cfgs = make_configs(base_sets, r.k_lim, r.first_scene);
  run_reference(opt, base, base_sets, r);
  r.res = run_sweep(opt, r.cfgs, r.ref);
  r.limits = find_limits(opt, base_sets, r);
  if (interrupted()) {
    std::cerr << "softcontact: claims interrupted; nothing written\n";
    return 1;
  }
  const fs::path out(opt.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw OutputError("cannot create the output folder " + out.string());
  write_claims(r, opt, out);
  if (!opt.quiet) std::cerr << "softcontact claims: " << r.cfgs.size() << " runs → " << out.string() << "\n";
  return 0;
}

}  // namespace app
