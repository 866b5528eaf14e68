#include "study.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "app/analysis/metrics.hpp"
#include "report.hpp"
#include "runner.hpp"
#include "sim/base/atomic_file.hpp"
#include "sim/world.hpp"
#include "study_knobs.hpp"
#ifdef SOFTCONTACT_HAVE_RENDER
#include "render/context.hpp"
#include "render/png_writer.hpp"
#include "render/renderer.hpp"
#endif

namespace app {
namespace fs = std::filesystem;
using nlohmann::json;
using sim::Vec3;

namespace {
using analysis::median;

// What a run records.
struct RunData {
  std::vector<double> t;
  std::vector<Vec3> F;                     // feedback force (probe) or net contact force on body 0, per step
  std::vector<std::vector<sim::MatX3>> x;  // reference only: per sample, per body, displacement x − X
  std::vector<std::vector<Vec3>> u;        // configurations: per sample, the region points' displacements
  std::vector<std::vector<uint8_t>> ever;  // reference only: per body, vertex ever colliding
  double max_depth = 0, cg_mean = 0;
  sim::StageTimes med;              // medians per stage
  double ms_step = 0, ms_mean = 0;  // median and mean wall time of a step
  std::string failed;               // non-empty: the configuration diverged (its message)
  int tets = 0, vertices = 0, steps = 0;
  double dt = 0;
  long long tunnelling = 0;
};

struct Region {
  std::vector<std::vector<int>> verts;  // per body, reference vertex ids
  std::vector<sim::MatX3> rest;         // per body, the reference rest positions (all vertices)
  size_t size() const {
    size_t n = 0;
    for (const auto& v : verts) n += v.size();
    return n;
  }
};

// Field by field, the median of the steps' stage times (each field's own median, so the fields
// need not come from one step), and the median of their totals.
sim::StageTimes median_per_stage(const std::vector<sim::StageTimes>& ts, double& total) {
  using S = sim::StageTimes;
  using P = sim::PhaseTimes;
  std::vector<double> v(ts.size());
  auto med = [&](auto get) {
    for (size_t k = 0; k < ts.size(); ++k) v[k] = get(ts[k]);
    return median(v);
  };
  S m;
  for (double S::*f : {&S::detect, &S::depth, &S::penalty, &S::stage3, &S::stage4, &S::integrate})
    m.*f = med([f](const S& t) { return t.*f; });
  for (double P::*f : {&P::rotate, &P::assemble, &P::solve}) m.model.*f = med([f](const S& t) { return t.model.*f; });
  total = med([](const S& t) { return t.total(); });
  return m;
}

bool run_config(const sim::Scene& s, const std::vector<double>& sample_t, const Region* region, RunData& d) {
  sim::World w = sim::build_world(s);
  const int nb = static_cast<int>(w.bodies().size());
  d.dt = s.world.dt;
  d.steps = s.steps();
  for (const auto& b : w.bodies()) d.tets += static_cast<int>(b->cfg.mesh.T.rows()), d.vertices += b->num_vertices();
  std::vector<std::vector<sim::Attachment>> emb(nb);
  if (region)
    for (int b = 0; b < nb; ++b)
      emb[b] =
          sim::embed_points(w.bodies()[b]->cfg.mesh.V, w.bodies()[b]->cfg.mesh.T, region->verts[b], region->rest[b]);
  else
    for (int b = 0; b < nb; ++b) d.ever.emplace_back(w.bodies()[b]->num_vertices(), 0);
  std::vector<long long> sample_step;
  for (double ts : sample_t) sample_step.push_back(std::llround(ts / d.dt));
  size_t next = 0;
  std::vector<sim::StageTimes> times;
  long long cg = 0;
  double total = 0;
  for (int k = 0; k < d.steps; ++k) {
    if (interrupted()) return false;
    sim::StepReport r;
    try {
      r = w.step();
    } catch (const sim::NumericalError& e) {
      // A configuration too coarse or too stiff for its time step is a result, not a failure of the study.
      d.failed = e.what();
      d.steps = k;
      break;
    }
    total += r.ms.total();
    Vec3 F = r.probe_force;
    if (!s.probe) F = w.bodies()[0]->contact.response.colwise().sum().transpose();
    d.t.push_back(r.t);
    d.F.push_back(F);
    d.max_depth = std::max(d.max_depth, r.max_depth);
    d.tunnelling += r.probe_tunnelling;
    cg += r.solver_iterations;
    times.push_back(r.ms);
    if (!region)
      for (int b = 0; b < nb; ++b)
        for (int vtx : w.bodies()[b]->contact.colliding) d.ever[b][vtx] = 1;
    while (next < sample_step.size() && sample_step[next] <= k + 1) {
      if (sample_step[next] == k + 1) {
        if (!region) {
          std::vector<sim::MatX3> xs;
          for (const auto& b : w.bodies()) xs.push_back(b->state.x - b->cfg.mesh.V);
          d.x.push_back(std::move(xs));
        } else {
          std::vector<Vec3> us;
          for (int b = 0; b < nb; ++b) {
            const auto& B = *w.bodies()[b];
            for (const auto& a : emb[b]) {
              Vec3 u = Vec3::Zero();
              for (int c = 0; c < 4; ++c) {
                const int vtx = B.cfg.mesh.T(a.tet, c);
                u += a.bary[c] * (B.state.x.row(vtx) - B.cfg.mesh.V.row(vtx)).transpose();
              }
              us.push_back(u);
            }
          }
          d.u.push_back(std::move(us));
        }
      }
      ++next;
    }
  }
  d.med = median_per_stage(times, d.ms_step);
  d.ms_mean = d.steps ? total / d.steps : 0;
  d.cg_mean = d.steps ? double(cg) / d.steps : 0;
  return true;
}

struct Row {
  std::string knob, value;
  bool baseline = false, reference = false;
  RunData d;
  double force_err = 0, disp_err = 0, jump = 0;
  bool pareto = false;
  // Mean wall time per simulated millisecond: what a configuration costs to run (the median step
  // says little when bodies sleep between contacts), comparable across time steps.
  double cost() const { return d.dt > 0 ? d.ms_mean * 1e-3 / d.dt : d.ms_mean; }
  double error(bool displacement) const { return d.failed.empty() ? (displacement ? disp_err : force_err) : NAN; }
};

std::string csv_text(const std::vector<Row>& rows) {
  std::ostringstream o;
  o << "knob,value,baseline,reference,tets,vertices,dt,steps,ms_step,ms_detect,ms_depth,ms_penalty,ms_stage3,ms_stage4,"
       "ms_integrate,ms_rotate,ms_assemble,ms_solve,ms_contact,ms_step_mean,ms_per_sim_ms,cg_iterations_mean,force_error,displacement_error,max_depth_m,force_jump,"
       "tunnelling_steps,pareto,failed\n";
  for (const auto& r : rows) {
    const auto& d = r.d;
    o << r.knob << "," << r.value << "," << r.baseline << "," << r.reference << "," << d.tets << "," << d.vertices
      << "," << num(d.dt) << "," << d.steps << "," << num(d.ms_step) << "," << num(d.med.detect) << ","
      << num(d.med.depth) << "," << num(d.med.penalty) << "," << num(d.med.stage3) << "," << num(d.med.stage4) << ","
      << num(d.med.integrate) << "," << num(d.med.model.rotate) << "," << num(d.med.model.assemble) << ","
      << num(d.med.model.solve) << "," << num(d.med.contact()) << "," << num(d.ms_mean) << "," << num(r.cost()) << ","
      << num(d.cg_mean) << "," << num(r.force_err) << "," << num(r.disp_err) << "," << num(d.max_depth) << ","
      << num(r.jump) << "," << d.tunnelling << "," << r.pareto << ",\"" << (d.failed.empty() ? "" : "diverged")
      << "\"\n";
  }
  return o.str();
}

}  // namespace

int run_study(const StudyOptions& opt) {
  std::vector<std::string> base_sets = opt.sets;
  if (opt.duration > 0) base_sets.push_back("/simulation/duration=" + num(opt.duration));
  const sim::Scene base = sim::load_scene(opt.scene, base_sets);
  if (opt.error != "force" && opt.error != "displacement")
    throw sim::InputError("--error: expected force or displacement, found '" + opt.error + "'");
  bool by_disp = opt.error == "displacement";
  std::vector<Knob> all = make_knobs(base), knobs;
  for (const auto& [name, vals] : opt.values) {
    auto it = std::find_if(all.begin(), all.end(), [&](const Knob& k) { return k.name == name; });
    if (it == all.end()) throw sim::InputError("--values " + name + ": not a knob of this scene");
    if (vals.empty()) throw sim::InputError("--values " + name + ": expected at least one value");
    it->values = vals;
  }
  if (opt.knobs.empty()) {
    knobs = all;
  } else {
    for (const auto& n : opt.knobs) {
      auto it = std::find_if(all.begin(), all.end(), [&](const Knob& k) { return k.name == n; });
      if (it == all.end()) {
        std::string known;
        for (const auto& k : all) known += (known.empty() ? "" : ", ") + k.name;
        throw sim::InputError("--knobs: '" + n + "' is not a knob of this scene (expected one of: " + known + ")");
      }
      knobs.push_back(*it);
    }
  }
  finish_knobs(all);
  finish_knobs(knobs);
  // Every configuration is parsed before anything runs, so a bad value fails in a second.
  auto scene_for = [&](const std::vector<std::string>& extra) {
    auto s = base_sets;
    s.insert(s.end(), extra.begin(), extra.end());
    return sim::load_scene(opt.scene, s);
  };
  std::vector<std::string> ref_sets;
  std::string ref_desc;
  for (const auto& k : all) {
    const auto s = k.sets(k.finest);
    ref_sets.insert(ref_sets.end(), s.begin(), s.end());
    ref_desc += (ref_desc.empty() ? "" : ", ") + k.name + " " + k.finest;
  }
  const sim::Scene ref_scene = scene_for(ref_sets);
  // The parsed (and meshed) scenes are kept for the run: each configuration is meshed once.
  struct Planned {
    std::string knob, value;
    bool baseline;
    std::optional<sim::Scene> scene;  // empty for a baseline row: it runs `base`
  };
  std::vector<Planned> plan;
  for (const auto& k : knobs)
    for (const auto& v : k.values) {
      sim::Scene sc = scene_for(k.sets(v));
      const bool baseline = v == k.baseline;
      plan.push_back({k.name, v, baseline, baseline ? std::nullopt : std::optional<sim::Scene>(std::move(sc))});
    }

  const fs::path out(opt.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw OutputError("cannot create the output folder " + out.string());

  // Samples for the displacement error: 100 Hz, on multiples of the coarsest time step swept.
  double coarsest = base.world.dt;
  for (const auto& k : knobs)
    if (k.name == "dt")
      for (const auto& v : k.values) coarsest = std::max(coarsest, base.world.dt * parse_number("dt", v));
  const double interval = coarsest * std::max(1.0, std::round(0.01 / coarsest));
  std::vector<double> sample_t;
  for (double t = interval; t <= base.duration + 1e-9; t += interval) sample_t.push_back(t);

  auto say = [&](const std::string& m) {
    if (!opt.quiet) std::cerr << "softcontact study: " << m << "\n";
  };
  say("reference (" + ref_desc + "), " + std::to_string(ref_scene.steps()) + " steps");
  Row ref;
  ref.knob = "reference", ref.value = "finest", ref.reference = true;
  if (!run_config(ref_scene, sample_t, nullptr, ref.d)) {
    std::cerr << "softcontact: study interrupted during the reference run; nothing written\n";
    return 1;
  }
  if (!ref.d.failed.empty()) {
    std::cerr << "softcontact: study: the reference run failed: " << ref.d.failed << "\n";
    return 1;
  }
  Region region;
  for (size_t b = 0; b < ref_scene.bodies.size(); ++b) {
    std::vector<int> v;
    for (size_t i = 0; i < ref.d.ever[b].size(); ++i)
      if (ref.d.ever[b][i]) v.push_back(static_cast<int>(i));
    region.verts.push_back(std::move(v));
    region.rest.push_back(ref_scene.bodies[b].mesh.V);
  }
  std::vector<std::vector<Vec3>> ref_u;
  double ref_u2 = 0, ref_f2 = 0;
  for (const auto& xs : ref.d.x) {
    std::vector<Vec3> us;
    for (size_t b = 0; b < region.verts.size(); ++b)
      for (int v : region.verts[b]) {
        us.push_back(xs[b].row(v).transpose());
        ref_u2 += us.back().squaredNorm();
      }
    ref_u.push_back(std::move(us));
  }
  ref.d.x.clear();
  for (const auto& f : ref.d.F) ref_f2 += f.squaredNorm();
  if (!by_disp && !(ref_f2 > 0)) {
    by_disp = true;
    say("the reference has no contact force: the Pareto front and the plot use the displacement error");
  }
  say("reference: " + num(ref.d.ms_mean) + " ms/step (mean), " + std::to_string(region.size()) +
      " contact-region points");

  auto continuity_of = [](const RunData& d) {
    const Continuity c = force_continuity(d.F);
    return c.mean_force > 0 ? c.rms_jump / c.mean_force : 0.0;
  };
  ref.jump = continuity_of(ref.d);
  std::vector<Row> rows{ref};
  std::map<std::string, size_t> done;  // override set -> row (the baseline recurs in every series)
  auto write_csv = [&] { sim::write_file_atomic((out / "study.csv").string(), csv_text(rows)); };
  for (size_t i = 0; i < plan.size(); ++i) {
    const auto& p = plan[i];
    const Knob& k = *std::find_if(knobs.begin(), knobs.end(), [&](const Knob& x) { return x.name == p.knob; });
    auto sets = k.sets(p.value);
    std::string key;
    for (const auto& s : p.baseline ? std::vector<std::string>{} : sets) key += s + ";";
    Row row;
    row.knob = p.knob, row.value = p.value, row.baseline = p.baseline;
    if (auto it = done.find(key); it != done.end()) {
      row.d = rows[it->second].d;
      row.force_err = rows[it->second].force_err, row.disp_err = rows[it->second].disp_err;
      row.jump = rows[it->second].jump;
    } else {
      if (!run_config(p.scene ? *p.scene : base, sample_t, &region, row.d)) {
        write_csv();
        std::cerr << "softcontact: study interrupted; " << (out / "study.csv").string() << " holds the " << rows.size()
                  << " finished rows\n";
        return 1;
      }
      row.force_err = ref_f2 > 0 ? analysis::relative_l2_resampled(ref.d.t, ref.d.F, row.d.t, row.d.F) : NAN;
      if (!row.d.failed.empty()) row.force_err = NAN;
      double e2 = 0;
      for (size_t s = 0; s < ref_u.size() && s < row.d.u.size(); ++s)
        for (size_t j = 0; j < ref_u[s].size(); ++j) e2 += (row.d.u[s][j] - ref_u[s][j]).squaredNorm();
      row.disp_err = ref_u2 > 0 && row.d.failed.empty() ? std::sqrt(e2 / ref_u2) : NAN;
      row.jump = continuity_of(row.d);
      done[key] = rows.size();
    }
    say("[" + std::to_string(i + 1) + "/" + std::to_string(plan.size()) + "] " + p.knob + " = " + p.value + ": " +
        (row.d.failed.empty() ? num(row.d.ms_mean) + " ms/step (mean), force error " + num(row.force_err) +
                                    ", displacement error " + num(row.disp_err)
                              : "failed: " + row.d.failed));
    rows.push_back(std::move(row));
    write_csv();
  }
  // The scene's own settings once more, last: how far apart two runs of the same work are on this
  // machine in this study — cost differences below that are noise.
  double first_cost = NAN, repeat_cost = NAN;
  if (auto it = done.find(""); it != done.end()) {
    Row again;
    if (!run_config(base, sample_t, nullptr, again.d)) {
      write_csv();
      std::cerr << "softcontact: study interrupted; " << (out / "study.csv").string() << " holds the " << rows.size()
                << " finished rows\n";
      return 1;
    }
    if (again.d.failed.empty()) first_cost = rows[it->second].cost(), repeat_cost = again.cost();
    say("the scene's settings again: " + num(repeat_cost) + " ms per simulated ms (first run " + num(first_cost) + ")");
  }
  // Pareto front over distinct configurations: cost against the chosen error.
  {
    std::vector<double> c, e;
    for (const auto& r : rows) c.push_back(r.cost()), e.push_back(r.error(by_disp));
    const auto front = analysis::pareto_front(c, e);
    for (size_t i = 0; i < rows.size(); ++i) rows[i].pareto = front[i];
  }
  write_csv();

  // study.md
  std::ostringstream md;
  md << "# Accuracy against time: " << base.name << "\n\n"
     << "Scene `" << opt.scene << "`, " << num(base.duration) << " s simulated; measured " << today() << " on "
     << machine_line() << ", one thread.\n\n"
     << "Reference: the finest setting of every knob (" << ref_desc << "): " << ref.d.tets << " tets, "
     << num(ref.d.ms_mean)
     << " ms per step (mean). Each row changes one knob from the scene's own settings (marked *scene*).\n\n"
     << "- **force error**: relative L2 error of the "
     << (base.probe ? "probe's feedback force" : "net contact force on " + base.bodies[0].name)
     << " over the run, against the reference, resampled at the reference's steps;\n"
     << "- **displacement error**: relative RMS error of the displacement of the contact region (the " << region.size()
     << " points that collided in the reference), every " << num(interval * 1e3) << " ms;\n"
     << "- **max depth**: the deepest residual penetration of the run;\n"
     << "- **jump**: RMS step-to-step change of the force over its mean (force continuity; lower is smoother; it "
        "depends on the time step);\n"
     << "- **ms/step**: median wall time of a whole step, of which **contact** is stages 1–4 (medians); "
        "**rotate / assemble / solve**: the deformable model's phases (medians, ms, summed over the bodies: per-tet "
        "rotations and stresses, forces and system matrix, linear solve) and **CG its** the mean solver iterations a "
        "step (XPBD's own for the XPBD row), which show where a knob's time goes; **ms/sim ms**: "
        "mean wall time per simulated millisecond (mean step × 1 ms / dt), the cost of the run, compared across time "
        "steps (the median says little when bodies sleep between contacts);\n"
     << "- **Pareto**: ◆ = no other row is both cheaper (ms/sim ms) and more accurate ("
     << (by_disp ? "displacement" : "force")
     << " error; `--error` chooses). Timings of rows "
        "within a few per cent of each other are within the machine's noise.\n\n"
     << "| knob | value | tets | dt (ms) | ms/step | contact (ms) | rotate / assemble / solve (ms) | CG its | ms/sim ms | "
        "force error | displacement error | max depth (mm) | jump | Pareto |\n"
     << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|:-:|\n";
  for (const auto& r : rows) {
    char b[640];
    const sim::PhaseTimes& m = r.d.med.model;
    std::snprintf(
        b, sizeof b,
        "| %s | %s%s | %d | %.3g | %.3f | %.4f | %.3f / %.3f / %.3f | %.1f | %.3f | %.3g | %.3g | %.3f | %.3g | %s |\n",
        r.knob.c_str(), r.value.c_str(), r.baseline ? " *scene*" : "", r.d.tets, r.d.dt * 1e3, r.d.ms_step,
        r.d.med.contact(), m.rotate, m.assemble, m.solve, r.d.cg_mean, r.cost(), r.force_err, r.disp_err,
        r.d.max_depth * 1e3, r.jump, r.pareto ? "◆" : "");
    md << b;
    if (!r.d.failed.empty()) md << "|  | ↳ " << r.d.failed << " |  |  |  |  |  |  |  |  |  |  |  |  |\n";
  }
  if (std::isfinite(repeat_cost) && first_cost > 0) {
    char b[320];
    std::snprintf(
        b, sizeof b,
        "\nThe scene's own settings, run again after every row: %.3f ms/sim ms against %.3f the first time "
        "(%+.0f %%) — cost differences between rows smaller than that are this machine's noise, not the knob.\n",
        repeat_cost, first_cost, 100.0 * (repeat_cost / first_cost - 1.0));
    md << b;
  }
  md << "\nKnobs: ";
  for (size_t i = 0; i < knobs.size(); ++i) md << (i ? "; " : "") << "`" << knobs[i].name << "` " << knobs[i].what;
  md << ".\n";
  sim::write_file_atomic((out / "study.md").string(), md.str());

#ifdef SOFTCONTACT_HAVE_RENDER
  if (opt.images) {
    render::Plot pl;
    pl.title = base.name + ": " + (by_disp ? "displacement" : "force") +
               " error against the reference vs cost (one knob at a time from the scene's settings)";
    pl.xlabel = "wall ms per simulated ms (mean step time x 1 ms / dt)";
    pl.ylabel = by_disp ? "displacement error (relative RMS)" : "force error (relative L2)";
    pl.log_x = pl.log_y = true;
    for (size_t k = 0; k < knobs.size(); ++k) {
      render::Plot::Series se;
      se.name = knobs[k].name;
      se.color = kPalette[k % kColors];
      se.markers = true;
      for (const auto& r : rows)
        if (r.knob == knobs[k].name) se.x.push_back(r.cost()), se.y.push_back(r.error(by_disp));
      pl.series.push_back(std::move(se));
    }
    render::Plot::Series front;
    front.name = "Pareto front";
    front.color = {0.1f, 0.1f, 0.1f};
    std::vector<std::pair<double, double>> fp;
    for (const auto& r : rows)
      if (r.pareto && r.error(by_disp) > 0) fp.emplace_back(r.cost(), r.error(by_disp));
    std::sort(fp.begin(), fp.end());
    for (auto [x, y] : fp) front.x.push_back(x), front.y.push_back(y);
    pl.series.push_back(std::move(front));
    write_plot(opt.backend, pl, out / "accuracy_vs_time.png");
  }
#endif
  say("wrote " + (out / "study.csv").string() + ", study.md" + (opt.images ? ", accuracy_vs_time.png" : ""));
  return 0;
}

}  // namespace app
