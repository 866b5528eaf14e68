#include "hertz.hpp"
#include "app/scene_load.hpp"

#include <filesystem>
#include <iostream>
#include <sstream>

#include "app/analysis/indentation.hpp"
#include "report.hpp"
#include "runner.hpp"
#include "sim/io/atomic_file.hpp"

namespace app {
namespace fs = std::filesystem;

namespace {

// hertz.md: the set-up, what is compared, and one row a mesh spacing.
std::string hertz_md(const std::vector<sim::Scene>& scenes, const std::vector<double>& hs,
                     const std::vector<analysis::IndentationResult>& res) {
  const sim::Material& m = scenes[0].bodies[0].material;
  std::ostringstream md;
  md << "# Hertz contact: " << scenes[0].name << "\n\n"
     << "Rigid sphere R = " << num(res[0].R * 1e3) << " mm, E = " << num(m.young_modulus)
     << " Pa, ν = " << num(m.poisson_ratio) << " (E* = " << num(res[0].E_star) << " Pa); measured " << today() << " on "
     << machine_line()
     << ".\nF_Hertz = 4/3 · E* · √R · δ^{3/2} at the indenter's approach δ (rest top of the block − lowest point of the "
        "sphere), as in a displacement-controlled test; the error is taken over the hold at the end of the run. The "
        "residual depth is how far the sphere stays inside the mesh (the penalty method's share of the error); "
        "*max displacement* is the body's largest downward vertex displacement, and *error at it* compares the force "
        "with Hertz at that displacement (the body's own response, without the residual penetration).\n\n"
     << "| h (mm) | tets | max displacement (mm) | approach δ (mm) | residual depth (mm) | F (N) | F_Hertz (N) | error | RMS error, loading | error at max displacement | ms/step |\n"
     << "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (size_t i = 0; i < hs.size(); ++i) {
    const auto& r = res[i];
    char b[400];
    std::snprintf(
        b, sizeof b, "| %.2f | %d | %.3f | %.3f | %.3f | %.4f | %.4f | %+.1f %% | %.1f %% | %+.0f %% | %.2f |\n",
        hs[i] * 1e3, r.tets, r.hold_indentation * 1e3, r.hold_approach * 1e3, r.hold_depth * 1e3, r.hold_force,
        r.hold_hertz, 100 * r.rel_error, 100 * r.rms_loading_error, 100 * r.rel_error_elastic, r.ms_per_step);
    md << b;
  }
  return md.str();
}

#ifdef SOFTCONTACT_HAVE_RENDER
// hertz.png: the force against the approach while loading, per spacing, and Hertz's curve.
render::Plot hertz_plot(const std::vector<sim::Scene>& scenes, const std::vector<double>& hs,
                        const std::vector<analysis::IndentationResult>& res) {
  const sim::Material& m = scenes[0].bodies[0].material;
  render::Plot pl;
  pl.title = scenes[0].name + ": feedback force vs the sphere's approach, per mesh spacing, and Hertz";
  pl.xlabel = "approach delta (mm)";
  pl.ylabel = "F (N)";
  double dmax = 0;
  for (size_t i = 0; i < res.size(); ++i) {
    render::Plot::Series se;
    se.name = "h = " + num(hs[i] * 1e3) + " mm (" + std::to_string(res[i].tets) + " tets)";
    se.color = kPalette[i % kColors];
    for (const auto& s : res[i].samples)
      if (s.t <= res[i].samples.back().t * 0.85) {  // the loading part; the hold is one point
        se.x.push_back(s.approach * 1e3), se.y.push_back(s.force);
        dmax = std::max(dmax, s.approach);
      }
    pl.series.push_back(std::move(se));
  }
  render::Plot::Series hz;
  hz.name = "Hertz";
  hz.color = {0.1f, 0.1f, 0.1f};
  for (int k = 0; k <= 100; ++k) {
    const double d = std::max(0.0, dmax) * k / 100.0;
    hz.x.push_back(d * 1e3), hz.y.push_back(analysis::hertz_force(m.young_modulus, m.poisson_ratio, res[0].R, d));
  }
  pl.series.push_back(std::move(hz));
  return pl;
}
#endif

}  // namespace

int run_hertz(const HertzOptions& opt) {
  std::vector<double> hs = opt.h.empty() ? std::vector<double>{0.005, 0.004, 0.0032, 0.0025} : opt.h;
  std::vector<sim::Scene> scenes;
  for (double h : hs) {
    auto s = opt.sets;
    s.push_back("/bodies/0/mesh/h=" + num(h));
    scenes.push_back(app::load_scene(opt.scene, s));
    if (scenes.back().bodies.size() != 1 || !scenes.back().probe)
      throw sim::InputError(opt.scene + ": expected one body and a probe for `hertz`");
  }
  const fs::path out(opt.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw OutputError("cannot create the output folder " + out.string());
  std::vector<analysis::IndentationResult> res;
  std::ostringstream sum, curves;
  sum << "h,tets,vertices,mean_edge,hold_indentation,hold_approach,hold_residual_depth,hold_force,hertz_force,rel_error,"
         "rel_error_elastic,rms_loading_error,ms_step\n";
  curves << "h,t,approach,indentation,force,hertz,max_depth\n";
  for (size_t i = 0; i < hs.size(); ++i) {
    if (interrupted()) {
      std::cerr << "softcontact: hertz interrupted; nothing written\n";
      return 1;
    }
    if (!opt.quiet) std::cerr << "softcontact hertz: h = " << num(hs[i] * 1e3) << " mm\n";
    res.push_back(analysis::run_indentation(scenes[i]));
    const auto& r = res.back();
    sum << num(hs[i]) << "," << r.tets << "," << r.vertices << "," << num(r.mean_edge) << "," << num(r.hold_indentation)
        << "," << num(r.hold_approach) << "," << num(r.hold_depth) << "," << num(r.hold_force) << ","
        << num(r.hold_hertz) << "," << num(r.rel_error) << "," << num(r.rel_error_elastic) << ","
        << num(r.rms_loading_error) << "," << num(r.ms_per_step) << "\n";
    for (const auto& s : r.samples)
      curves << num(hs[i]) << "," << num(s.t) << "," << num(s.approach) << "," << num(s.indentation) << ","
             << num(s.force) << "," << num(s.hertz) << "," << num(s.max_depth) << "\n";
    if (!opt.quiet)
      std::cerr << "  " << r.tets << " tets: F = " << num(r.hold_force) << " N at δ = " << num(r.hold_approach * 1e3)
                << " mm, Hertz " << num(r.hold_hertz) << " N, error " << num(100 * r.rel_error) << " %\n";
  }
  sim::write_file_atomic((out / "hertz.csv").string(), sum.str());
  sim::write_file_atomic((out / "hertz_curves.csv").string(), curves.str());
  sim::write_file_atomic((out / "hertz.md").string(), hertz_md(scenes, hs, res));
#ifdef SOFTCONTACT_HAVE_RENDER
  if (opt.images) write_plot(opt.backend, hertz_plot(scenes, hs, res), out / "hertz.png");
#endif
  return 0;
}

}  // namespace app
