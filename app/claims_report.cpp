#include <cmath>
#include <sstream>

#include "app/claims_run.hpp"
#include "app/report.hpp"
#include "app/run_support.hpp"
#include "sim/io/atomic_file.hpp"
#ifdef SOFTCONTACT_HAVE_RENDER
#include "render/plot.hpp"
#endif

namespace app {

namespace fs = std::filesystem;

namespace {

std::string opt_num(double v) { return std::isfinite(v) ? short_num(v) : std::string("–"); }

std::string claims_csv(const ClaimsResults& r) {
  std::ostringstream csv;
  csv << "series,method,knob,value,diverged,rms_jump_over_mean,mean_force_N,residual_penetration_mm,"
         "max_penetration_mm,torque_error_mean,torque_error_max,interface_rms_mm,end_colliding,force_error,"
         "step_ms_p99,step_ms_max,steps_over_deadline\n";
  for (size_t i = 0; i < r.cfgs.size(); ++i) {
    const Outcome& o = r.res[i];
    const Config& c = r.cfgs[i];
    csv << c.series << "," << c.method << "," << c.knob << "," << c.value << "," << (o.diverged ? 1 : 0) << ","
        << num(o.smooth) << "," << num(o.mean_force) << "," << num(o.residual_mm) << "," << num(o.peak_mm) << ","
        << num(o.torque_mean) << "," << num(o.torque_max) << "," << num(o.interface_rms_mm) << "," << o.end_colliding
        << "," << num(o.force_error) << "," << num(o.step_ms.p99) << "," << num(o.step_ms.max) << ","
        << o.step_ms.over_deadline << "\n";
  }
  return csv.str();
}

std::string stable_k_csv(const ClaimsResults& r) {
  std::ostringstream csv;
  csv << "method,largest_stable_k_N_per_m,bounded,rms_jump_over_mean,residual_penetration_mm\n";
  for (const Limit& L : r.limits)
    csv << L.method << "," << num(L.k) << "," << (L.bounded ? 1 : 0) << "," << num(L.at.smooth) << ","
        << num(L.at.residual_mm) << "\n";
  return csv.str();
}

// claims.md's opening: what is measured, the baselines' estimated and measured limits of k, and
// the fine reference.
void write_md_head(std::ostringstream& md, const ClaimsResults& r) {
  const sim::Scene& base = *r.base;
  const sim::ResponseParams& rp = base.world.response;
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
     << num(base.world.dt * 1e3) << " ms): **k ≈ " << sig2(r.k_lim) << " N/m**; the scene sets k = " << num(rp.stiffness)
     << " N/m. Measured (the largest k whose force does not chatter: no divergence, and an RMS jump / mean below "
        "0.05 or within 5× the smoothest smaller k's; bisected in log k):";
  for (const Limit& L : r.limits) {
    md << " " << L.method << " ";
    if (L.k <= 0) md << "none of the sweep;";
    else
      md << (L.bounded ? "" : "above ") << "**" << short_num(L.k) << " N/m** (RMS jump / mean "
         << short_num(L.at.smooth) << ", residual " << short_num(L.at.residual_mm) << " mm);";
  }
  md << "\n\nForce error: RMS |F − F_ref| / RMS |F_ref| over the same window, F_ref from a fine reference run "
        "(the cancelled momentum penalty, `intersected` with `cancel_elastic` and n_s = 1, at Δt / "
     << r.ref.stride
     << ": the method nearest a hard contact the tool has; its own error is not in the number; its RMS jump / mean "
     << short_num(r.ro.smooth) << ", residual " << short_num(r.ro.residual_mm) << " mm).";
}

// The sweeps: one row a configuration.
void write_md_sweeps(std::ostringstream& md, const ClaimsResults& r) {
  const bool pair_scene = !r.base->probe;
  auto table = [&](size_t i0, size_t i1) {
    md << "\n\n| method | parameter | RMS jump / mean | residual (mm) | max depth (mm) | force error | torque mean / max |"
       << (pair_scene ? " interface (mm) |" : "") << "\n|---|---|---:|---:|---:|---:|---:|"
       << (pair_scene ? "---:|" : "") << "\n";
    for (size_t i = i0; i < i1; ++i) {
      const Outcome& o = r.res[i];
      md << "| " << r.cfgs[i].series << " | " << r.cfgs[i].knob << " = " << r.cfgs[i].value << " | ";
      if (o.diverged) {
        md << "diverged | | | | |" << (pair_scene ? " |" : "") << "\n";
        continue;
      }
      md << short_num(o.smooth) << " | " << short_num(o.residual_mm) << " | " << short_num(o.peak_mm) << " | "
         << opt_num(o.force_error) << " | " << short_num(o.torque_mean) << " / " << short_num(o.torque_max) << " |"
         << (pair_scene ? " " + opt_num(o.interface_rms_mm) + " |" : "") << "\n";
    }
  };
  table(0, r.first_scene);
}

// The contact surface per method at the scene's settings, over the measured window; surface.csv
// per step.
std::string write_md_surface(std::ostringstream& md, const ClaimsResults& r) {
  const sim::Scene& base = *r.base;
  const bool pair_scene = !base.probe;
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
     << "; per step in surface.csv. The step's wall time against its deadline Δt = " << num(base.world.dt * 1e3)
     << " ms on this machine (one thread; claims.csv has every configuration's).\n\n"
     << "| method | RMS jump / mean | penetration (mm) | area (mm²) |" << (pair_scene ? " interface (mm) |" : "")
     << " force error | step p99 / max (ms) | steps over Δt |\n|---|---:|---:|---:|" << (pair_scene ? "---:|" : "")
     << "---:|---:|---:|\n";
  std::ostringstream surf;
  surf << "method,t,max_penetration_mm,contact_area_mm2,interface_rms_mm\n";
  for (size_t i = r.first_scene; i < r.cfgs.size(); ++i) {
    const Outcome& o = r.res[i];
    md << "| " << r.cfgs[i].value << " | ";
    if (o.diverged) {
      md << "diverged | | |" << (pair_scene ? " |" : "") << " | | |\n";
      continue;
    }
    md << short_num(o.smooth) << " | " << short_num(window_mean(o.depth_mm)) << " | "
       << short_num(window_mean(o.area_mm2)) << " |"
       << (pair_scene ? " " + short_num(window_mean(o.interface_mm)) + " |" : "") << " " << opt_num(o.force_error)
       << " | " << short_num(o.step_ms.p99) << " / " << short_num(o.step_ms.max) << " | " << o.step_ms.over_deadline
       << " of " << o.step_ms.steps << " |\n";
    for (size_t k = 0; k < o.t.size(); ++k)
      surf << r.cfgs[i].value << "," << num(o.t[k]) << "," << num(o.depth_mm[k]) << "," << num(o.area_mm2[k]) << ","
           << num(o.interface_mm[k]) << "\n";
  }  return surf.str();
}

#ifdef SOFTCONTACT_HAVE_RENDER
void write_plots(const ClaimsResults& r, const ClaimsOptions& opt, const fs::path& out) {
  const sim::Scene& base = *r.base;
  const bool pair_scene = !base.probe;
  // Smoothness against each accuracy measure, each method a curve over its parameter.
  auto trade_off = [&](const std::string& what, double Outcome::*x, const fs::path& file) {
    render::Plot pl;
    pl.title = base.name + ": smoothness against " + what + ", each method over its parameter";
    pl.xlabel = what;
    pl.ylabel = "RMS jump / mean (log)";
    pl.log_y = true;
    for (size_t i = 0; i < r.first_scene; ++i) {
      if (pl.series.empty() || pl.series.back().name != r.cfgs[i].series) {
        render::Plot::Series se;
        se.name = r.cfgs[i].series;
        se.color = kPalette[pl.series.size() % kColors];
        se.markers = true;
        pl.series.push_back(std::move(se));
      }
      if (r.res[i].diverged || !std::isfinite(r.res[i].*x)) continue;
      render::Plot::Series& se = pl.series.back();
      se.x.push_back(r.res[i].*x);
      se.y.push_back(r.res[i].smooth);
      se.labels.push_back(r.cfgs[i].value);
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
    for (size_t i = r.first_scene; i < r.cfgs.size(); ++i) {
      render::Plot::Series se;
      se.name = r.cfgs[i].value;
      se.color = kPalette[(i - r.first_scene) % kColors];
      for (size_t k = 0; k < r.res[i].t.size(); ++k)
        if (std::isfinite((r.res[i].*y)[k])) se.x.push_back(r.res[i].t[k]), se.y.push_back((r.res[i].*y)[k]);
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

}  // namespace

void write_claims(const ClaimsResults& r, const ClaimsOptions& opt, const fs::path& out) {
  std::ostringstream md;
  write_md_head(md, r);
  write_md_sweeps(md, r);
  const std::string surface = write_md_surface(md, r);
  sim::write_file_atomic((out / "claims.csv").string(), claims_csv(r));
  sim::write_file_atomic((out / "claims.md").string(), md.str());
  sim::write_file_atomic((out / "stable_k.csv").string(), stable_k_csv(r));
  sim::write_file_atomic((out / "surface.csv").string(), surface);
#ifdef SOFTCONTACT_HAVE_RENDER
  if (opt.images) write_plots(r, opt, out);
#else
  (void)opt;
#endif
}

}  // namespace app
