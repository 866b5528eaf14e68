#include "claims.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "app/analysis/metrics.hpp"
#include "report.hpp"
#include "run_support.hpp"
#include "runner.hpp"
#include "sim/base/atomic_file.hpp"
#include "sim/models/deformable.hpp"

namespace app {

namespace fs = std::filesystem;

namespace {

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
};

std::string sig2(double v) {  // two significant digits, as a user would write a swept k ("180", "5.6")
  char b[32];
  std::snprintf(b, sizeof b, "%.2g", v);
  std::snprintf(b, sizeof b, "%g", std::stod(b));
  return b;
}

Outcome run_one(const std::string& file, const std::vector<std::string>& sets) {
  Outcome o;
  const sim::Scene s = sim::load_scene(file, sets);
  sim::World w = sim::build_world(s);
  const std::vector<int> pair = pair_bodies(s);
  const bool probe = w.has_probe();
  const int steps = s.steps();
  std::vector<sim::Vec3> f;
  std::vector<double> depth;
  double tsum = 0;
  int tn = 0;
  try {
    for (int k = 0; k < steps; ++k) {
      const sim::StepReport r = w.step();
      f.push_back(probe ? r.probe_force : pair.empty() ? sim::Vec3::Zero() : net_response(w, pair[0]));
      depth.push_back(r.max_depth);
      if (r.n_colliding > 0) tsum += r.torque_error, ++tn, o.torque_max = std::max(o.torque_max, r.torque_error);
    }
  } catch (const sim::NumericalError& e) {
    o.diverged = true;
    o.why = e.what();
    return o;
  }
  // A probe scene is measured over its whole path; a body–body scene over its second half, once
  // the initial overlap has been pushed apart (its resting contact).
  const size_t from = probe ? 0 : f.size() / 2;
  const analysis::Continuity c =
      analysis::force_continuity(std::vector<sim::Vec3>(f.begin() + static_cast<std::ptrdiff_t>(from), f.end()));
  o.mean_force = c.mean_force;
  o.smooth = c.mean_force > 0 ? c.rms_jump / c.mean_force : 0;
  int in_contact = 0;
  for (size_t k = from; k < depth.size(); ++k) {
    o.peak_mm = std::max(o.peak_mm, depth[k] * 1e3);
    if (depth[k] > 0) o.residual_mm += depth[k] * 1e3, ++in_contact;
  }
  if (in_contact) o.residual_mm /= in_contact;
  o.torque_mean = tn ? tsum / tn : 0;
  // The interface of a body–body pair: how far its colliding points lie from one plane.
  std::vector<sim::Vec3> pts;
  for (int b : pair)
    for (int v : w.bodies()[b]->contact.colliding) pts.push_back(sim::row3(w.bodies()[b]->state.x, v));
  o.end_colliding = static_cast<int>(pts.size());
  if (pts.size() >= 4) {
    Eigen::MatrixXd P(pts.size(), 3);
    for (size_t i = 0; i < pts.size(); ++i) P.row(i) = pts[i].transpose();
    const Eigen::RowVector3d mean = P.colwise().mean();
    P.rowwise() -= mean;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(P, Eigen::ComputeThinV);
    const Eigen::Vector3d n = svd.matrixV().col(2);
    o.interface_rms_mm = std::sqrt((P * n).squaredNorm() / double(pts.size())) * 1e3;
  } else {
    o.interface_rms_mm = NAN;  // fewer than 4 colliding points: no interface to fit
  }
  return o;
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
  const sim::Scene base = sim::load_scene(opt.scene, base_sets);
  if (!base.probe && pair_bodies(base).empty())
    throw sim::InputError(opt.scene + ": expected a probe or a body–body pair (claims measures a contact force)");
  const double k_lim = baseline_stiffness_limit(base);
  const sim::ResponseParams& rp = base.world.response;
  // Each method over its own parameter; the scene's own setting is a point of every curve.
  std::vector<Config> cfgs;
  auto add = [&](const std::string& series, const std::string& method, const std::string& knob,
                 const std::string& value, const std::string& ptr) {
    Config c{series, method, knob, value, base_sets};
    c.sets.push_back("/simulation/method=\"" + method + "\"");
    if (!ptr.empty()) c.sets.push_back(ptr + "=" + value);
    cfgs.push_back(std::move(c));
  };
  for (const char* m : {"linear", "exponential"})
    for (double f : {0.5, 1.0, 2.0, 4.0, 8.0, 16.0})
      add(m, m, "k (N/m)", sig2(f * k_lim), "/simulation/response/stiffness");
  for (double ns : {1.0, 2.0, 5.0, 10.0})
    add("intersected", "intersected", "n_s", num(ns), "/simulation/response/depth_steps");
  for (double l : {0.25, 0.5, 0.75}) add("paper: λ", "paper", "λ", num(l), "/simulation/response/attenuation");
  for (double mu : {0.1, 0.3, 0.6}) add("paper: μ", "paper", "μ", num(mu), "/simulation/response/mu");
  for (double r : {0.0, 0.1, 0.3})
    add("paper: share ramp", "paper", "share_ramp", num(r), "/simulation/response/share_ramp");
  // Two at a time (each run is single-threaded and deterministic; the results do not depend on it).
  std::vector<Outcome> res(cfgs.size());
  std::atomic<size_t> next{0};
  std::mutex io;
  auto worker = [&] {
    for (size_t i; (i = next++) < cfgs.size() && !interrupted();) {
      res[i] = run_one(opt.scene, cfgs[i].sets);
      if (!opt.quiet) {
        std::lock_guard<std::mutex> lk(io);
        std::cerr << "softcontact claims: " << cfgs[i].method << " " << cfgs[i].knob << " = " << cfgs[i].value
                  << (res[i].diverged ? ": diverged" : "") << "\n";
      }
    }
  };
  {
    std::thread t(worker);
    worker();
    t.join();
  }
  // The baselines' measured limit: the sweep's first k whose force chatters (diverges, or its RMS
  // jump / mean exceeds both 0.05 and 5× the smoothest smaller k's), bisected in log k three times.
  struct Limit {
    std::string method;
    double k = 0;  // the largest k found stable (0: none in the sweep)
    Outcome at;
    bool bounded = false;  // a chattering k was found above it
  };
  std::vector<Limit> limits;
  for (const char* m : {"linear", "exponential"}) {
    Limit L;
    L.method = m;
    double best = INFINITY;
    auto chatters = [&](const Outcome& o) { return o.diverged || (o.smooth > 5 * best && o.smooth > 0.05); };
    double k_hi = 0;
    for (size_t i = 0; i < cfgs.size() && !interrupted(); ++i) {
      if (cfgs[i].method != m) continue;
      if (chatters(res[i])) {
        k_hi = std::stod(cfgs[i].value);
        break;
      }
      best = std::min(best, res[i].smooth);
      L.k = std::stod(cfgs[i].value), L.at = res[i];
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
      }
    }
    limits.push_back(L);
  }
  if (interrupted()) {
    std::cerr << "softcontact: claims interrupted; nothing written\n";
    return 1;
  }
  const fs::path out(opt.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw OutputError("cannot create the output folder " + out.string());
  std::ostringstream csv, md, csv_limits;
  csv_limits << "method,largest_stable_k_N_per_m,bounded,rms_jump_over_mean,residual_penetration_mm\n";
  csv << "series,method,knob,value,diverged,rms_jump_over_mean,mean_force_N,residual_penetration_mm,"
         "max_penetration_mm,torque_error_mean,torque_error_max,interface_rms_mm,end_colliding\n";
  for (size_t i = 0; i < cfgs.size(); ++i) {
    const Outcome& o = res[i];
    csv << cfgs[i].series << "," << cfgs[i].method << "," << cfgs[i].knob << "," << cfgs[i].value << ","
        << (o.diverged ? 1 : 0) << "," << num(o.smooth) << "," << num(o.mean_force) << "," << num(o.residual_mm) << ","
        << num(o.peak_mm) << "," << num(o.torque_mean) << "," << num(o.torque_max) << "," << num(o.interface_rms_mm)
        << "," << o.end_colliding << "\n";
  }
  const bool pair_scene = !base.probe;
  md << "# Trade-off: " << base.name << "\n\n"
     << "Each method swept over its own parameter (the scene's other settings as given); measured " << today() << " on "
     << machine_line() << ". Smoothness: RMS step-to-step jump of the "
     << (pair_scene ? "net contact force on " + base.bodies[pair_bodies(base)[0]].name
                    : std::string("probe's feedback force"))
     << " over its mean (lower is smoother)"
     << (pair_scene ? ", over the run's second half (the resting contact, once the initial overlap is pushed apart)"
                    : "")
     << ". Accuracy: the residual penetration, the deepest point's depth averaged over "
        "the steps with contact in that window (lower is better). Torque: how far stages 3–4 move the contact force's moment, in "
        "units of Σ|F| times the body's mean edge (mean and max over the steps with contact; 0 for methods without "
        "them)."
     << (pair_scene ? " Interface: the colliding points' RMS distance from their best-fit plane at the end (mm)." : "")
     << "\n\nThe explicit baselines' stability estimate 4·m/Δt² (m the median mass of the free surface vertices "
        "that may collide, Δt = "
     << num(base.world.dt * 1e3) << " ms): **k ≈ " << sig2(k_lim) << " N/m**; the scene sets k = " << num(rp.stiffness)
     << " N/m. Measured (the largest k whose force does not chatter: no divergence, and an RMS jump / mean below "
        "0.05 or within 5× the smoothest smaller k's; bisected in log k):";
  for (const Limit& L : limits) {
    md << " " << L.method << " ";
    if (L.k <= 0) md << "none of the sweep;";
    else
      md << (L.bounded ? "" : "above ") << "**" << short_num(L.k) << " N/m** (RMS jump / mean "
         << short_num(L.at.smooth) << ", residual " << short_num(L.at.residual_mm) << " mm);";
    csv_limits << L.method << "," << num(L.k) << "," << (L.bounded ? 1 : 0) << "," << num(L.at.smooth) << ","
               << num(L.at.residual_mm) << "\n";
  }
  md << "\n\n| method | parameter | RMS jump / mean | residual (mm) | max depth (mm) | torque mean / max |"
     << (pair_scene ? " interface (mm) |" : "") << "\n|---|---|---:|---:|---:|---:|" << (pair_scene ? "---:|" : "")
     << "\n";
  for (size_t i = 0; i < cfgs.size(); ++i) {
    const Outcome& o = res[i];
    md << "| " << cfgs[i].series << " | " << cfgs[i].knob << " = " << cfgs[i].value << " | ";
    if (o.diverged) {
      md << "diverged | | | |" << (pair_scene ? " |" : "") << "\n";
      continue;
    }
    md << short_num(o.smooth) << " | " << short_num(o.residual_mm) << " | " << short_num(o.peak_mm) << " | "
       << short_num(o.torque_mean) << " / " << short_num(o.torque_max) << " |"
       << (pair_scene ? " " + (std::isfinite(o.interface_rms_mm) ? short_num(o.interface_rms_mm) : "–") + " |" : "")
       << "\n";
  }
  sim::write_file_atomic((out / "claims.csv").string(), csv.str());
  sim::write_file_atomic((out / "claims.md").string(), md.str());
  sim::write_file_atomic((out / "stable_k.csv").string(), csv_limits.str());
#ifdef SOFTCONTACT_HAVE_RENDER
  if (opt.images) {
    render::Plot pl;
    pl.title = base.name + ": smoothness against residual penetration, each method over its parameter";
    pl.xlabel = "residual penetration (mm)";
    pl.ylabel = "RMS jump / mean (log)";
    pl.log_y = true;
    for (size_t i = 0; i < cfgs.size(); ++i) {
      if (pl.series.empty() || pl.series.back().name != cfgs[i].series) {
        render::Plot::Series se;
        se.name = cfgs[i].series;
        se.color = kPalette[pl.series.size() % kColors];
        se.markers = true;
        pl.series.push_back(std::move(se));
      }
      if (res[i].diverged) continue;
      render::Plot::Series& se = pl.series.back();
      se.x.push_back(res[i].residual_mm);
      se.y.push_back(res[i].smooth);
      se.labels.push_back(cfgs[i].value);
    }
    write_plot(opt.backend, pl, out / "trade_off.png");
  }
#endif
  if (!opt.quiet) std::cerr << "softcontact claims: " << cfgs.size() << " runs → " << out.string() << "\n";
  return 0;
}

}  // namespace app
