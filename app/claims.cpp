#include "claims.hpp"
#include "app/scene_load.hpp"

#include <Eigen/Eigenvalues>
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
#include "sim/io/atomic_file.hpp"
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
  double force_error = NAN;  // RMS |F − F_ref| / RMS |F_ref| over the measured window (NAN: no reference)
  // Per step: the contact surface (body–body: the pair's first body; probe: the probed body).
  std::vector<double> t, depth_mm, interface_mm, area_mm2;
  std::vector<sim::Vec3> force;
};

// The fine reference: its contact force at each of its steps, `stride` of them per scene step.
struct Reference {
  int stride = 1;
  std::vector<sim::Vec3> f;
};

// RMS distance (m) of the points from their best-fit plane (NAN for fewer than 4).
double plane_rms(const std::vector<sim::Vec3>& pts) {
  if (pts.size() < 4) return NAN;
  sim::Vec3 c = sim::Vec3::Zero();
  for (const sim::Vec3& p : pts) c += p;
  c /= double(pts.size());
  sim::Mat3 C = sim::Mat3::Zero();
  for (const sim::Vec3& p : pts) C += (p - c) * (p - c).transpose();
  Eigen::SelfAdjointEigenSolver<sim::Mat3> es(C);
  return std::sqrt(std::max(es.eigenvalues()[0], 0.0) / double(pts.size()));
}

const char kAtScene[] = "at the scene's settings";

std::string sig2(double v) {  // two significant digits, as a user would write a swept k ("180", "5.6")
  char b[32];
  std::snprintf(b, sizeof b, "%.2g", v);
  std::snprintf(b, sizeof b, "%g", std::stod(b));
  return b;
}

Outcome run_one(const std::string& file, const std::vector<std::string>& sets, const Reference* ref = nullptr,
                std::vector<sim::Vec3>* all_forces = nullptr) {
  Outcome o;
  const sim::Scene s = sim::load_scene(file, sets);
  sim::World w = sim::build_world(s);
  const std::vector<int> pair = pair_bodies(s);
  const bool probe = w.has_probe();
  const int steps = s.steps();
  // The body whose contact surface is measured, and its surface triangles around each vertex.
  int body = pair.empty() ? -1 : pair[0];
  for (const auto& [a, b] : s.pairs)
    if (probe && b == sim::kProbe) body = a;
  std::vector<std::vector<int>> faces_of;
  if (body >= 0) {
    const sim::MatX3i& F = w.bodies()[body]->rest.faces;
    faces_of.resize(w.bodies()[body]->num_vertices());
    for (int f = 0; f < F.rows(); ++f)
      for (int k = 0; k < 3; ++k) faces_of[F(f, k)].push_back(f);
  }
  std::vector<double> depth;
  double tsum = 0;
  int tn = 0;
  std::vector<sim::Vec3> pts;
  try {
    for (int k = 0; k < steps; ++k) {
      const sim::StepReport r = w.step();
      o.force.push_back(probe ? r.probe_force : pair.empty() ? sim::Vec3::Zero() : net_response(w, pair[0]));
      depth.push_back(r.max_depth);
      if (r.n_colliding > 0) tsum += r.torque_error, ++tn, o.torque_max = std::max(o.torque_max, r.torque_error);
      if (body < 0) continue;
      // The contact surface now: its area (a third of each surface triangle per colliding corner)
      // and, body–body, how far the colliding points of both bodies lie from one plane.
      const sim::Body& B = *w.bodies()[body];
      double area = 0;
      for (int v : w.contact(body).colliding)
        for (int f : faces_of[v]) {
          const sim::Vec3 a = sim::row3(B.state.x, B.rest.faces(f, 0)), b = sim::row3(B.state.x, B.rest.faces(f, 1)),
                          c = sim::row3(B.state.x, B.rest.faces(f, 2));
          area += (b - a).cross(c - a).norm() / 6.0;
        }
      pts.clear();
      for (int bi : pair)
        for (int v : w.contact(bi).colliding) pts.push_back(sim::row3(w.bodies()[bi]->state.x, v));
      o.t.push_back(r.t);
      o.depth_mm.push_back(r.max_depth * 1e3);
      o.area_mm2.push_back(area * 1e6);
      o.interface_mm.push_back(probe ? NAN : plane_rms(pts) * 1e3);
    }
  } catch (const sim::NumericalError& e) {
    o.diverged = true;
    o.why = e.what();
    return o;
  }
  if (all_forces) *all_forces = o.force;
  // A probe scene is measured over its whole path; a body–body scene over its second half, once
  // the initial overlap has been pushed apart (its resting contact).
  const size_t from = probe ? 0 : o.force.size() / 2;
  const analysis::Continuity c = analysis::force_continuity(
      std::vector<sim::Vec3>(o.force.begin() + static_cast<std::ptrdiff_t>(from), o.force.end()));
  o.mean_force = c.mean_force;
  o.smooth = c.mean_force > 0 ? c.rms_jump / c.mean_force : 0;
  int in_contact = 0;
  for (size_t k = from; k < depth.size(); ++k) {
    o.peak_mm = std::max(o.peak_mm, depth[k] * 1e3);
    if (depth[k] > 0) o.residual_mm += depth[k] * 1e3, ++in_contact;
  }
  if (in_contact) o.residual_mm /= in_contact;
  o.torque_mean = tn ? tsum / tn : 0;
  // The force error against the fine reference, sampled at this run's step times.
  if (ref) {
    double e2 = 0, r2 = 0;
    for (size_t k = from; k < o.force.size(); ++k) {
      const size_t j = (k + 1) * static_cast<size_t>(ref->stride) - 1;
      if (j >= ref->f.size()) break;
      e2 += (o.force[k] - ref->f[j]).squaredNorm();
      r2 += ref->f[j].squaredNorm();
    }
    if (r2 > 0) o.force_error = std::sqrt(e2 / r2);
  }
  // The interface of a body–body pair at the end.
  pts.clear();
  for (int b : pair)
    for (int v : w.contact(b).colliding) pts.push_back(sim::row3(w.bodies()[b]->state.x, v));
  o.end_colliding = static_cast<int>(pts.size());
  o.interface_rms_mm = plane_rms(pts) * 1e3;
  return o;
}

// The body whose contact surface claims measures: a pair's first body, or the probed body.
std::string surface_body_name(const sim::Scene& s) {
  const std::vector<int> pair = pair_bodies(s);
  if (!s.probe && !pair.empty()) return s.bodies[pair[0]].name;
  for (const auto& [a, b] : s.pairs)
    if (b == sim::kProbe) return s.bodies[a].name;
  return "?";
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
  if (!base.probe && pair_bodies(base).empty())
    throw sim::InputError(opt.scene + ": expected a probe or a body–body pair (claims measures a contact force)");
  const double k_lim = baseline_stiffness_limit(base);
  const sim::ResponseParams& rp = base.world.response;
  // Each method over its own parameter; the scene's own setting is a point of every curve.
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
  const size_t first_scene = cfgs.size();
  for (const char* m : {"paper", "intersected", "linear", "exponential"}) add(kAtScene, m, "method", m, "");
  add(kAtScene, "paper", "method", "paper+cancel", "", {cancel});
  add(kAtScene, "intersected", "method", "intersected+cancel", "", {cancel});
  add(kAtScene, "paper", "method", "paper+moment", "", {moment});
  // The fine reference for the force error: the momentum penalty closest to a hard contact that
  // the tool has (cancelled, n_s = 1), at a quarter of the scene's Δt.
  Reference ref;
  ref.stride = 4;
  Outcome ro;
  {
    std::vector<std::string> sets = base_sets;
    for (const char* kv : {"/simulation/method=\"intersected\"", "/simulation/response/depth_steps=1",
                           "/simulation/response/cancel_elastic=true"})
      sets.push_back(kv);
    sets.push_back("/simulation/dt=" + num(base.world.dt / ref.stride));
    if (!opt.quiet) std::cerr << "softcontact claims: the fine reference (Δt / " << ref.stride << ")\n";
    ro = run_one(opt.scene, sets, nullptr, &ref.f);
    if (ro.diverged) throw sim::NumericalError("claims: the fine reference diverged: " + ro.why);
  }
  // Two at a time (each run is single-threaded and deterministic; the results do not depend on it).
  std::vector<Outcome> res(cfgs.size());
  std::atomic<size_t> next{0};
  std::mutex io;
  auto worker = [&] {
    for (size_t i; (i = next++) < cfgs.size() && !interrupted();) {
      res[i] = run_one(opt.scene, cfgs[i].sets, &ref);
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
    for (size_t i = 0; i < first_scene && !interrupted(); ++i) {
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
         "max_penetration_mm,torque_error_mean,torque_error_max,interface_rms_mm,end_colliding,force_error\n";
  for (size_t i = 0; i < cfgs.size(); ++i) {
    const Outcome& o = res[i];
    csv << cfgs[i].series << "," << cfgs[i].method << "," << cfgs[i].knob << "," << cfgs[i].value << ","
        << (o.diverged ? 1 : 0) << "," << num(o.smooth) << "," << num(o.mean_force) << "," << num(o.residual_mm) << ","
        << num(o.peak_mm) << "," << num(o.torque_mean) << "," << num(o.torque_max) << "," << num(o.interface_rms_mm)
        << "," << o.end_colliding << "," << num(o.force_error) << "\n";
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
  md << "\n\nForce error: RMS |F − F_ref| / RMS |F_ref| over the same window, F_ref from a fine reference run "
        "(the cancelled momentum penalty, `intersected` with `cancel_elastic` and n_s = 1, at Δt / "
     << ref.stride
     << ": the method nearest a hard contact the tool has; its own error is not in the number; its RMS jump / mean "
     << short_num(ro.smooth) << ", residual " << short_num(ro.residual_mm) << " mm).";
  auto opt_num = [](double v) { return std::isfinite(v) ? short_num(v) : std::string("–"); };
  auto table = [&](size_t i0, size_t i1) {
    md << "\n\n| method | parameter | RMS jump / mean | residual (mm) | max depth (mm) | force error | torque mean / max |"
       << (pair_scene ? " interface (mm) |" : "") << "\n|---|---|---:|---:|---:|---:|---:|"
       << (pair_scene ? "---:|" : "") << "\n";
    for (size_t i = i0; i < i1; ++i) {
      const Outcome& o = res[i];
      md << "| " << cfgs[i].series << " | " << cfgs[i].knob << " = " << cfgs[i].value << " | ";
      if (o.diverged) {
        md << "diverged | | | | |" << (pair_scene ? " |" : "") << "\n";
        continue;
      }
      md << short_num(o.smooth) << " | " << short_num(o.residual_mm) << " | " << short_num(o.peak_mm) << " | "
         << opt_num(o.force_error) << " | " << short_num(o.torque_mean) << " / " << short_num(o.torque_max) << " |"
         << (pair_scene ? " " + opt_num(o.interface_rms_mm) + " |" : "") << "\n";
    }
  };
  table(0, first_scene);
  // The contact surface per method at the scene's settings, over the measured window.
  const size_t from_step = pair_scene ? static_cast<size_t>(base.steps() / 2) : 0;
  auto window_mean = [&](const std::vector<double>& v) {
    double sum = 0;
    int n = 0;
    for (size_t k = from_step; k < v.size(); ++k)
      if (std::isfinite(v[k]) && v[k] > 0) sum += v[k], ++n;
    return n ? sum / n : 0.0;
  };
  md << "\n\n## The contact surface at the scene's settings\n\nOver the same window, the steps with contact: "
        "the deepest penetration, the contact area (a third of each surface triangle of "
     << surface_body_name(base) << " per colliding corner)"
     << (pair_scene ? ", the interface's RMS distance from its best-fit plane" : "")
     << "; per step in surface.csv.\n\n| method | RMS jump / mean | penetration (mm) | area (mm²) |"
     << (pair_scene ? " interface (mm) |" : "") << " force error |\n|---|---:|---:|---:|" << (pair_scene ? "---:|" : "")
     << "---:|\n";
  std::ostringstream surf;
  surf << "method,t,max_penetration_mm,contact_area_mm2,interface_rms_mm\n";
  for (size_t i = first_scene; i < cfgs.size(); ++i) {
    const Outcome& o = res[i];
    md << "| " << cfgs[i].value << " | ";
    if (o.diverged) {
      md << "diverged | | |" << (pair_scene ? " |" : "") << " |\n";
      continue;
    }
    md << short_num(o.smooth) << " | " << short_num(window_mean(o.depth_mm)) << " | "
       << short_num(window_mean(o.area_mm2)) << " |"
       << (pair_scene ? " " + short_num(window_mean(o.interface_mm)) + " |" : "") << " " << opt_num(o.force_error)
       << " |\n";
    for (size_t k = 0; k < o.t.size(); ++k)
      surf << cfgs[i].value << "," << num(o.t[k]) << "," << num(o.depth_mm[k]) << "," << num(o.area_mm2[k]) << ","
           << num(o.interface_mm[k]) << "\n";
  }
  sim::write_file_atomic((out / "claims.csv").string(), csv.str());
  sim::write_file_atomic((out / "claims.md").string(), md.str());
  sim::write_file_atomic((out / "stable_k.csv").string(), csv_limits.str());
  sim::write_file_atomic((out / "surface.csv").string(), surf.str());
#ifdef SOFTCONTACT_HAVE_RENDER
  if (opt.images) {
    // Smoothness against each accuracy measure, each method a curve over its parameter.
    auto trade_off = [&](const std::string& what, double Outcome::*x, const fs::path& file) {
      render::Plot pl;
      pl.title = base.name + ": smoothness against " + what + ", each method over its parameter";
      pl.xlabel = what;
      pl.ylabel = "RMS jump / mean (log)";
      pl.log_y = true;
      for (size_t i = 0; i < first_scene; ++i) {
        if (pl.series.empty() || pl.series.back().name != cfgs[i].series) {
          render::Plot::Series se;
          se.name = cfgs[i].series;
          se.color = kPalette[pl.series.size() % kColors];
          se.markers = true;
          pl.series.push_back(std::move(se));
        }
        if (res[i].diverged || !std::isfinite(res[i].*x)) continue;
        render::Plot::Series& se = pl.series.back();
        se.x.push_back(res[i].*x);
        se.y.push_back(res[i].smooth);
        se.labels.push_back(cfgs[i].value);
      }
      write_plot(opt.backend, pl, file);
    };
    trade_off("residual penetration (mm)", &Outcome::residual_mm, out / "trade_off.png");
    trade_off("force error against the fine reference", &Outcome::force_error, out / "trade_off_force_error.png");
    // The contact surface over time, one curve per method at the scene's settings.
    auto over_time = [&](const std::string& what, std::vector<double> Outcome::*y, const fs::path& file) {
      render::Plot pl;
      pl.title = base.name + ": " + what + " over time, each method at the scene's settings";
      pl.xlabel = "t (s)";
      pl.ylabel = what;
      for (size_t i = first_scene; i < cfgs.size(); ++i) {
        render::Plot::Series se;
        se.name = cfgs[i].value;
        se.color = kPalette[(i - first_scene) % kColors];
        for (size_t k = 0; k < res[i].t.size(); ++k)
          if (std::isfinite((res[i].*y)[k])) se.x.push_back(res[i].t[k]), se.y.push_back((res[i].*y)[k]);
        pl.series.push_back(std::move(se));
      }
      write_plot(opt.backend, pl, file);
    };
    over_time("penetration (mm)", &Outcome::depth_mm, out / "surface_penetration.png");
    over_time("contact area (mm²)", &Outcome::area_mm2, out / "surface_area.png");
    if (pair_scene)
      over_time("interface RMS from its plane (mm)", &Outcome::interface_mm, out / "surface_interface.png");
  }
#endif
  if (!opt.quiet) std::cerr << "softcontact claims: " << cfgs.size() << " runs → " << out.string() << "\n";
  return 0;
}

}  // namespace app
