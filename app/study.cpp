#include "study.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include "app/analysis/metrics.hpp"
#include "report.hpp"
#include "runner.hpp"
#include "sim/base/atomic_file.hpp"
#include "sim/mesh/embedding.hpp"
#include "sim/world.hpp"
#include "study_plan.hpp"
#include "study_result.hpp"
#ifdef SOFTCONTACT_HAVE_RENDER
#include "render/plot.hpp"
#endif

namespace app {
namespace fs = std::filesystem;
using sim::Vec3;

namespace {
using analysis::median;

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

// One configuration, one job: its force per step, its displacement fields at `sample_t` (when
// `fields`), the vertices that ever collided, its timings. False when interrupted.
bool run_config(const sim::Scene& s, const std::vector<double>& sample_t, bool fields, RunData& d) {
  sim::World w = sim::build_world(s);
  d.machine = machine_line(), d.date = today();
  d.dt = s.world.dt;
  d.steps = s.steps();
  for (const auto& b : w.bodies()) {
    d.tets += static_cast<int>(b->cfg.mesh.T.rows()), d.vertices += b->num_vertices();
    d.V.push_back(b->cfg.mesh.V), d.T.push_back(b->cfg.mesh.T);
    d.ever.emplace_back(b->num_vertices(), 0);
  }
  std::vector<long long> sample_step;
  if (fields)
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
    if (!s.probe) F = w.contact(0).response.colwise().sum().transpose();
    d.t.push_back(r.t);
    d.F.push_back(F);
    d.max_depth = std::max(d.max_depth, r.max_depth);
    d.tunnelling += r.probe_tunnelling;
    cg += r.solver_iterations;
    times.push_back(r.ms);
    for (size_t b = 0; b < w.bodies().size(); ++b)
      for (int vtx : w.contact(b).colliding) d.ever[b][vtx] = 1;
    for (; next < sample_step.size() && sample_step[next] <= k + 1; ++next)
      if (sample_step[next] == k + 1) {
        std::vector<sim::MatX3> xs;
        for (const auto& b : w.bodies()) xs.push_back(b->state.x - b->cfg.mesh.V);
        d.x.push_back(std::move(xs));
      }
  }
  d.med = median_per_stage(times, d.ms_step);
  d.ms_mean = d.steps ? total / d.steps : 0;
  d.cg_mean = d.steps ? double(cg) / d.steps : 0;
  return true;
}

// What the rows are measured against: the reference's force, and the displacement of its
// contact region (the vertices that ever collided) at every sample.
struct Reference {
  bool present = false;
  std::vector<double> t;
  std::vector<Vec3> F;
  double f2 = 0, u2 = 0;
  std::vector<std::vector<int>> verts;            // per body, the region's reference vertex ids
  std::vector<sim::MatX3> rest;                   // per body, the reference rest positions
  std::vector<std::vector<std::vector<Vec3>>> u;  // per sample, per body, per region point
  size_t size() const {
    size_t n = 0;
    for (const auto& v : verts) n += v.size();
    return n;
  }
};

Reference make_reference(const RunData& d) {
  Reference r;
  r.present = true;
  r.t = d.t, r.F = d.F;
  for (size_t b = 0; b < d.ever.size(); ++b) {
    std::vector<int> v;
    for (size_t i = 0; i < d.ever[b].size(); ++i)
      if (d.ever[b][i]) v.push_back(static_cast<int>(i));
    r.verts.push_back(std::move(v));
    r.rest.push_back(d.V[b]);
  }
  for (const auto& xs : d.x) {
    std::vector<std::vector<Vec3>> us(r.verts.size());
    for (size_t b = 0; b < r.verts.size(); ++b)
      for (int v : r.verts[b]) {
        us[b].push_back(xs[b].row(v).transpose());
        r.u2 += us[b].back().squaredNorm();
      }
    r.u.push_back(std::move(us));
  }
  for (const auto& f : r.F) r.f2 += f.squaredNorm();
  return r;
}

struct Row {
  std::string knob, value;
  bool baseline = false, reference = false;
  RunData d;  // its scalars (the arrays are dropped once scored)
  double force_err = NAN, disp_err = NAN, jump = 0;
  bool pareto = false;
  // Mean wall time per simulated millisecond: what a configuration costs to run (the median step
  // says little when bodies sleep between contacts), comparable across time steps.
  double cost() const { return d.dt > 0 ? d.ms_mean * 1e-3 / d.dt : d.ms_mean; }
  double error(bool displacement) const { return d.failed.empty() ? (displacement ? disp_err : force_err) : NAN; }
};

double continuity_of(const RunData& d) {
  const Continuity c = force_continuity(d.F);
  return c.mean_force > 0 ? c.rms_jump / c.mean_force : 0.0;
}

// The row's errors against the reference (NaN without one, or when the run diverged): the force
// resampled at the reference's steps, the region's displacement embedded in the row's own mesh.
void score(Row& row, RunData&& d, const Reference& ref) {
  row.d = std::move(d);
  RunData& r = row.d;
  row.jump = continuity_of(r);
  if (ref.present && r.failed.empty()) {
    if (ref.f2 > 0) row.force_err = analysis::relative_l2_resampled(ref.t, ref.F, r.t, r.F);
    double e2 = 0;
    for (size_t b = 0; !r.x.empty() && b < ref.verts.size() && b < r.V.size(); ++b) {  // no fields: no embedding
      std::vector<int> pos(ref.rest[b].rows(), -1);
      for (size_t j = 0; j < ref.verts[b].size(); ++j) pos[ref.verts[b][j]] = static_cast<int>(j);
      const auto emb = sim::embed_points(r.V[b], r.T[b], ref.verts[b], ref.rest[b]);
      for (size_t s = 0; s < ref.u.size() && s < r.x.size(); ++s)
        for (const auto& a : emb) {
          Vec3 u = Vec3::Zero();
          for (int c = 0; c < 4; ++c) u += a.bary[c] * r.x[s][b].row(r.T[b](a.tet, c)).transpose();
          e2 += (u - ref.u[s][b][pos[a.vertex]]).squaredNorm();
        }
    }
    if (ref.u2 > 0) row.disp_err = std::sqrt(e2 / ref.u2);
  }
  r.t.clear(), r.F.clear(), r.x.clear(), r.V.clear(), r.T.clear(), r.ever.clear();
}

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

// What the reports say besides the rows: where they were measured and what is missing.
struct ReportInfo {
  std::set<std::string> machines, dates;
  double first_cost = NAN, repeat_cost = NAN;  // the scene's settings, first and again
  std::vector<std::string> missing;            // jobs without a result ("3 (dt 0.5)")
  bool by_disp = false;
  size_t region = 0;
  double interval = 0;
};

// study.md's opening: what halving the error of the scene's settings costs, and the cheapest
// setting within 5 % of the reference — or that none is.
std::string plain_answer(const std::vector<Row>& rows, bool by_disp) {
  const std::string err = by_disp ? "displacement error" : "force error";
  const Row* base = nullptr;
  for (const auto& r : rows)
    if (r.baseline && !r.reference && std::isfinite(r.error(by_disp))) base = base ? base : &r;
  if (!base || !(base->cost() > 0)) return "";
  const double e0 = base->error(by_disp), c0 = base->cost();
  const Row *half = nullptr, *close = nullptr, *best = nullptr;
  for (const auto& r : rows) {
    const double e = r.error(by_disp);
    if (r.reference || !std::isfinite(e)) continue;
    if (e <= 0.5 * e0 && (!half || r.cost() < half->cost())) half = &r;
    if (e <= 0.05 && (!close || r.cost() < close->cost())) close = &r;
    if (!best || e < best->error(by_disp)) best = &r;
  }
  auto name = [](const Row& r) { return "`" + r.knob + "` = " + r.value + (r.baseline ? " (the scene's)" : ""); };
  char b[512];
  std::string o = "**The answer.** ";
  if (half) {
    std::snprintf(b, sizeof b, "Halving the %s of the scene's settings (%.3g) costs ×%.2f the time: %s, at %.3g. ",
                  err.c_str(), e0, half->cost() / c0, name(*half).c_str(), half->error(by_disp));
  } else {
    std::snprintf(b, sizeof b,
                  "No single knob halves the %s of the scene's settings (%.3g); the most accurate row, %s, reaches "
                  "%.3g at ×%.2f the time. ",
                  err.c_str(), e0, name(*best).c_str(), best->error(by_disp), best->cost() / c0);
  }
  o += b;
  if (close) {
    std::snprintf(b, sizeof b, "The cheapest setting within 5 %% of the reference is %s (%.3g, ×%.2f the time).",
                  name(*close).c_str(), close->error(by_disp), close->cost() / c0);
  } else {
    std::snprintf(b, sizeof b, "No setting comes within 5 %% of the reference (the closest: %s, %.3g).",
                  name(*best).c_str(), best->error(by_disp));
  }
  return o + b +
         " One knob changes at a time; the time is the mean wall time per simulated ms (see the noise line below).\n\n";
}

void write_reports(const StudyPlan& plan, std::vector<Row>& rows, const ReportInfo& info, const fs::path& out,
                   bool images, const std::string& backend) {
  const bool by_disp = info.by_disp;
  // Pareto front over distinct configurations: cost against the chosen error.
  {
    std::vector<double> c, e;
    // The reference is what the errors are measured against, not a candidate.
    for (const auto& r : rows) c.push_back(r.cost()), e.push_back(r.reference ? NAN : r.error(by_disp));
    const auto front = analysis::pareto_front(c, e);
    for (size_t i = 0; i < rows.size(); ++i) rows[i].pareto = front[i];
  }
  sim::write_file_atomic((out / "study.csv").string(), csv_text(rows));

  std::string where;
  auto joined = [](const std::set<std::string>& s) {
    std::string o;
    for (const auto& x : s) o += (o.empty() ? "" : "; ") + x;
    return o;
  };
  if (info.machines.size() <= 1)
    where = "measured " + joined(info.dates) + " on " + joined(info.machines) + ", one thread";
  else
    where = "measured " + joined(info.dates) + " on " + std::to_string(info.machines.size()) + " machines (" +
            joined(info.machines) + "), one thread each: compare costs only between rows measured on one machine";
  const Row* ref = rows.empty() || !rows[0].reference ? nullptr : &rows[0];
  std::ostringstream md;
  md << "# Accuracy against time: " << plan.name << "\n\n"
     << "Scene `" << plan.scene_as_given << "`, " << num(plan.duration) << " s simulated; " << where << ".\n\n";
  if (!info.missing.empty()) {
    md << "**Incomplete:** " << info.missing.size() << " of " << plan.jobs.size() << " jobs have no result (";
    for (size_t i = 0; i < info.missing.size(); ++i) md << (i ? ", " : "") << "job " << info.missing[i];
    md << "); their rows are left out" << (ref ? "" : " and, without the reference, no row has an error") << ".\n\n";
  }
  md << plain_answer(rows, by_disp);
  md << "Reference: the finest setting of every knob (" << plan.ref_desc << ")";
  if (ref) md << ": " << ref->d.tets << " tets, " << num(ref->d.ms_mean) << " ms per step (mean)";
  md << ". Each row changes one knob from the scene's own settings (marked *scene*).\n\n"
     << "- **force error**: relative L2 error of the " << plan.force_of
     << " over the run, against the reference, resampled at the reference's steps;\n"
     << "- **displacement error**: relative RMS error of the displacement of the contact region (the " << info.region
     << " points that collided in the reference), every " << num(info.interval * 1e3) << " ms;\n"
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
    char b[640], fe[32] = "—", de[32] = "—";  // the reference's own errors are zero by definition
    if (!r.reference) {
      std::snprintf(fe, sizeof fe, "%.3g", r.force_err);
      std::snprintf(de, sizeof de, "%.3g", r.disp_err);
    }
    const sim::PhaseTimes& m = r.d.med.model;
    std::snprintf(
        b, sizeof b,
        "| %s | %s%s | %d | %.3g | %.3f | %.4f | %.3f / %.3f / %.3f | %.1f | %.3f | %s | %s | %.3f | %.3g | %s |\n",
        r.reference ? "**reference**" : r.knob.c_str(), r.reference ? "finest of every knob" : r.value.c_str(),
        r.baseline ? " *scene*" : "", r.d.tets, r.d.dt * 1e3, r.d.ms_step, r.d.med.contact(), m.rotate, m.assemble,
        m.solve, r.d.cg_mean, r.cost(), fe, de, r.d.max_depth * 1e3, r.jump, r.pareto ? "◆" : "");
    md << b;
    if (!r.d.failed.empty()) md << "|  | ↳ " << r.d.failed << " |  |  |  |  |  |  |  |  |  |  |  |  |\n";
  }
  if (std::isfinite(info.repeat_cost) && info.first_cost > 0) {
    char b[320];
    std::snprintf(
        b, sizeof b,
        "\nThe scene's own settings, run again after every row: %.3f ms/sim ms against %.3f the first time "
        "(%+.0f %%) — cost differences between rows smaller than that are this machine's noise, not the knob.\n",
        info.repeat_cost, info.first_cost, 100.0 * (info.repeat_cost / info.first_cost - 1.0));
    md << b;
  }
  md << "\nKnobs: ";
  for (size_t i = 0; i < plan.knobs.size(); ++i)
    md << (i ? "; " : "") << "`" << plan.knobs[i].name << "` " << plan.knobs[i].what;
  md << ".\n";
  sim::write_file_atomic((out / "study.md").string(), md.str());
#ifdef SOFTCONTACT_HAVE_RENDER
  if (images) {
    render::Plot pl;
    pl.title = plan.name + ": " + (by_disp ? "displacement" : "force") +
               " error against the reference vs cost (one knob at a time from the scene's settings)";
    pl.xlabel = "wall ms per simulated ms (mean step time x 1 ms / dt)";
    pl.ylabel = by_disp ? "displacement error (relative RMS)" : "force error (relative L2)";
    pl.log_x = pl.log_y = true;
    for (size_t k = 0; k < plan.knobs.size(); ++k) {
      render::Plot::Series se;
      se.name = plan.knobs[k].name;
      se.color = kPalette[k % kColors];
      se.markers = true;
      for (const auto& r : rows)
        if (r.knob == plan.knobs[k].name && !r.reference)
          se.x.push_back(r.cost()), se.y.push_back(r.error(by_disp)), se.labels.push_back(r.baseline ? "" : r.value);
      pl.series.push_back(std::move(se));
    }
    // The scene's own settings, where every knob's curve passes, labelled once.
    for (const auto& r : rows)
      if (r.baseline && !r.reference) {
        render::Plot::Series sc;
        sc.name = "the scene's settings";
        sc.color = {0.1f, 0.1f, 0.1f};
        sc.line = false, sc.markers = true;
        sc.x = {r.cost()}, sc.y = {r.error(by_disp)}, sc.labels = {"scene"};
        pl.series.push_back(std::move(sc));
        break;
      }
    // The reference has no error of its own: its cost, as a vertical line across the errors.
    double lo = INFINITY, hi = 0;
    for (const auto& r : rows)
      if (!r.reference && r.error(by_disp) > 0)
        lo = std::min(lo, r.error(by_disp)), hi = std::max(hi, r.error(by_disp));
    if (!rows.empty() && rows[0].reference && hi > 0) {
      render::Plot::Series rs;
      rs.name = "the reference's cost (its error is 0 by definition)";
      rs.color = {0.55f, 0.55f, 0.55f};
      rs.x = {rows[0].cost(), rows[0].cost()};
      rs.y = {lo, hi};
      pl.series.push_back(std::move(rs));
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
    write_plot(backend, pl, out / "accuracy_vs_time.png");
  }
#endif
}

std::string result_path(const fs::path& dir, int job) {
  char b[32];
  std::snprintf(b, sizeof b, "job-%04d.cbor", job + 1);
  return (dir / "results" / b).string();
}

std::string quoted(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

std::string job_line(const fs::path& dir, int job) {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) exe = "softcontact";
  return quoted(exe.string()) + " study --plan " + quoted(dir.string()) + " --job " + std::to_string(job + 1);
}

void make_folder(const fs::path& d) {
  std::error_code ec;
  fs::create_directories(d, ec);
  if (ec || !fs::is_directory(d)) throw OutputError("cannot create the output folder " + d.string());
}

// `study SCENE --plan DIR`: plan.json and jobs.txt, and an empty results/ folder.
int write_plan(const StudyOptions& opt) {
  const StudyPlan plan = make_plan(opt);
  const fs::path dir = fs::absolute(opt.plan).lexically_normal();
  if (fs::exists(dir / "plan.json")) {
    bool same = false;
    try {
      same = read_plan(dir.string()).id() == plan.id();
    } catch (const sim::InputError&) {}
    std::error_code ec;
    if (!same && fs::exists(dir / "results") && !fs::is_empty(dir / "results", ec))
      throw sim::InputError(opt.plan + " holds the results of another plan: remove them or choose another folder");
  }
  make_folder(dir / "results");
  sim::write_file_atomic((dir / "plan.json").string(), plan.to_json().dump(2) + "\n");
  std::string lines;
  for (size_t k = 0; k < plan.jobs.size(); ++k) lines += job_line(dir, static_cast<int>(k)) + "\n";
  sim::write_file_atomic((dir / "jobs.txt").string(), lines);
  if (!opt.quiet)
    std::cerr << "softcontact study: " << plan.jobs.size() << " jobs in " << (dir / "jobs.txt").string()
              << "; run them (e.g. parallel -j 2 < " << (dir / "jobs.txt").string()
              << "), then: softcontact study --collect " << opt.plan << "\n";
  return 0;
}

// `study --plan DIR --job K`: line K of jobs.txt. A finished result is not recomputed.
int run_job(const StudyOptions& opt) {
  const StudyPlan plan = read_plan(opt.plan);
  const int n = static_cast<int>(plan.jobs.size());
  if (opt.job < 1 || opt.job > n)
    throw sim::InputError("--job " + std::to_string(opt.job) + ": expected 1 to " + std::to_string(n) +
                          " (the lines of " + (fs::path(opt.plan) / "jobs.txt").string() + ")");
  const int k = opt.job - 1;
  const std::string file = result_path(opt.plan, k), id = plan.id();
  const std::string label =
      "study job " + std::to_string(opt.job) + "/" + std::to_string(n) + " (" + plan.jobs[k].what + ")";
  RunData d;
  std::string why;
  if (read_result(file, id, d, why)) {
    if (!opt.quiet) std::cerr << "softcontact: " << label << ": done already (" << file << ")\n";
    return 0;
  }
  if (file_hash(plan.scene) != plan.scene_hash)
    throw sim::InputError(plan.scene + ": the scene changed since the plan was written; write the plan again");
  const sim::Scene s = job_scene(plan, k);
  if (!run_config(s, plan.sample_t, plan.jobs[k].fields, d)) {
    std::cerr << "softcontact: " << label << " interrupted; no result written (run it again)\n";
    return 1;
  }
  make_folder(fs::path(file).parent_path());
  sim::write_file_atomic(file, result_bytes(d, id));
  if (!opt.quiet)
    std::cerr << "softcontact: " << label << ": "
              << (d.failed.empty() ? num(d.ms_mean) + " ms/step (mean)" : "diverged: " + d.failed) << ", wrote " << file
              << "\n";
  return 0;
}

// The jobs' results scored as they come, the reference first (the rows need its region), and
// the plan's rows from those found: the one-machine study and `--collect` share it.
class Scores {
 public:
  explicit Scores(const StudyPlan& plan) : plan_(plan), scored_(plan.jobs.size()) {
    info_.interval = plan.sample_t.empty() ? 0 : plan.sample_t[0];
    info_.by_disp = plan.error == "displacement";
  }
  void add(int k, RunData&& d) {
    info_.machines.insert(d.machine), info_.dates.insert(d.date);
    Row r;
    if (k == 0) {
      ref_ = make_reference(d);
      r.knob = "reference", r.value = "finest", r.reference = true;
      score(r, std::move(d), Reference{});
      r.force_err = r.disp_err = 0;
      info_.region = ref_.size();
      if (!(ref_.f2 > 0)) info_.by_disp = true;
    } else {
      score(r, std::move(d), ref_);
    }
    scored_[k] = std::move(r);
  }
  bool has(int k) const { return scored_[k].has_value(); }
  const Row& row(int k) const { return *scored_[k]; }
  bool switched_to_displacement() const { return info_.by_disp && plan_.error != "displacement"; }
  size_t region() const { return info_.region; }
  // The rows of the jobs scored so far, and what the report says about the rest.
  std::vector<Row> rows(ReportInfo& info) const {
    info = info_;
    std::vector<Row> out;
    if (has(0)) out.push_back(row(0));
    for (const auto& pr : plan_.rows) {
      if (!has(pr.job)) continue;
      Row r = row(pr.job);
      r.knob = pr.knob, r.value = pr.value, r.baseline = pr.baseline;
      out.push_back(std::move(r));
    }
    for (size_t k = 0; k < scored_.size(); ++k)
      if (!has(static_cast<int>(k))) info.missing.push_back(std::to_string(k + 1) + " (" + plan_.jobs[k].what + ")");
    const auto base = std::find_if(plan_.rows.begin(), plan_.rows.end(), [](const StudyRow& r) { return r.baseline; });
    if (plan_.repeat >= 0 && has(plan_.repeat) && base != plan_.rows.end() && has(base->job) &&
        row(plan_.repeat).d.failed.empty())
      info.first_cost = row(base->job).cost(), info.repeat_cost = row(plan_.repeat).cost();
    return out;
  }

 private:
  const StudyPlan& plan_;
  std::vector<std::optional<Row>> scored_;
  Reference ref_;
  ReportInfo info_;
};

// `study --collect DIR`: the reports from the results found; exit 1 naming the missing jobs.
int collect(const StudyOptions& opt) {
  const StudyPlan plan = read_plan(opt.collect);
  const std::string id = plan.id();
  StudyPlan p = plan;
  if (opt.error_given) p.error = opt.error;
  std::vector<std::string> why(plan.jobs.size());
  Scores sc(p);
  for (size_t k = 0; k < plan.jobs.size(); ++k) {
    RunData d;
    if (read_result(result_path(opt.collect, static_cast<int>(k)), id, d, why[k]))
      sc.add(static_cast<int>(k), std::move(d));
  }
  ReportInfo info;
  std::vector<Row> rows = sc.rows(info);
  const fs::path out = opt.out_given ? fs::path(opt.out) : fs::path(opt.collect);
  make_folder(out);
  write_reports(p, rows, info, out, opt.images, opt.backend);
  if (!info.missing.empty()) {
    std::string list;
    for (size_t k = 0, shown = 0; k < plan.jobs.size(); ++k)
      if (!why[k].empty() && shown++ < 8)
        list += (list.empty() ? "" : ", ") + std::to_string(k + 1) + " (" + why[k] + ")";
    std::cerr << "softcontact: study --collect: no result for " << info.missing.size() << " of " << plan.jobs.size()
              << " jobs: " << list << (info.missing.size() > 8 ? ", …" : "")
              << "; run them again (finished jobs are skipped): parallel < "
              << (fs::path(opt.collect) / "jobs.txt").string() << "\n";
    return 1;
  }
  if (!opt.quiet)
    std::cerr << "softcontact study: wrote " << (out / "study.csv").string() << ", study.md"
              << (opt.images ? ", accuracy_vs_time.png" : "") << "\n";
  return 0;
}

// The one-machine study: the plan's jobs in process, in order, the reports rewritten after each.
int run_in_process(const StudyOptions& opt) {
  std::vector<sim::Scene> scenes;
  const StudyPlan plan = make_plan(opt, &scenes);
  const fs::path out(opt.out);
  make_folder(out);
  auto say = [&](const std::string& m) {
    if (!opt.quiet) std::cerr << "softcontact study: " << m << "\n";
  };
  Scores sc(plan);
  auto run = [&](int k) {
    RunData d;
    if (!run_config(scenes[k], plan.sample_t, plan.jobs[k].fields, d)) return false;
    sc.add(k, std::move(d));
    return true;
  };
  auto write_csv = [&] {
    ReportInfo info;
    const std::vector<Row> rows = sc.rows(info);
    sim::write_file_atomic((out / "study.csv").string(), csv_text(rows));
    return rows.size();
  };
  auto stopped = [&] {
    std::cerr << "softcontact: study interrupted; " << (out / "study.csv").string() << " holds the " << write_csv()
              << " finished rows\n";
    return 1;
  };
  say("reference (" + plan.ref_desc + "), " + std::to_string(scenes[0].steps()) + " steps");
  if (!run(0)) {
    std::cerr << "softcontact: study interrupted during the reference run; nothing written\n";
    return 1;
  }
  if (!sc.row(0).d.failed.empty()) {
    std::cerr << "softcontact: study: the reference run failed: " << sc.row(0).d.failed << "\n";
    return 1;
  }
  if (sc.switched_to_displacement())
    say("the reference has no contact force: the Pareto front and the plot use the displacement error");
  say("reference: " + num(sc.row(0).d.ms_mean) + " ms/step (mean), " + std::to_string(sc.region()) +
      " contact-region points");
  write_csv();
  for (size_t i = 0; i < plan.rows.size(); ++i) {
    const StudyRow& pr = plan.rows[i];
    if (!sc.has(pr.job) && !run(pr.job)) return stopped();
    const Row& row = sc.row(pr.job);
    say("[" + std::to_string(i + 1) + "/" + std::to_string(plan.rows.size()) + "] " + pr.knob + " = " + pr.value +
        ": " +
        (row.d.failed.empty() ? num(row.d.ms_mean) + " ms/step (mean), force error " + num(row.force_err) +
                                    ", displacement error " + num(row.disp_err)
                              : "failed: " + row.d.failed));
    write_csv();
  }
  if (plan.repeat >= 0 && !run(plan.repeat)) return stopped();
  ReportInfo info;
  std::vector<Row> rows = sc.rows(info);
  if (std::isfinite(info.repeat_cost))
    say("the scene's settings again: " + num(info.repeat_cost) + " ms per simulated ms (first run " +
        num(info.first_cost) + ")");
  write_reports(plan, rows, info, out, opt.images, opt.backend);
  say("wrote " + (out / "study.csv").string() + ", study.md" + (opt.images ? ", accuracy_vs_time.png" : ""));
  return 0;
}

}  // namespace

int run_study(const StudyOptions& opt) {
  if (!opt.collect.empty()) return collect(opt);
  if (opt.job > 0) return run_job(opt);
  if (!opt.plan.empty()) return write_plan(opt);
  return run_in_process(opt);
}

}  // namespace app
