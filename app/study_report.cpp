#include "app/study_report.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "app/analysis/metrics.hpp"
#include "app/report.hpp"
#include "sim/io/atomic_file.hpp"
#ifdef SOFTCONTACT_HAVE_RENDER
#include "render/plot.hpp"
#endif

namespace app {
namespace fs = std::filesystem;

std::string csv_text(const std::vector<Row>& rows) {
  std::ostringstream o;
  o << "knob,value,baseline,reference,tets,vertices,dt,steps,ms_step,ms_detect,ms_depth,ms_penalty,ms_stage3,ms_stage4,"
       "ms_integrate,ms_rotate,ms_assemble,ms_solve,ms_contact,ms_step_mean,ms_per_sim_ms,cg_iterations_mean,force_error,displacement_error,max_depth_m,force_jump,"
       "tunnelling_steps,pareto,ms_step_p99,ms_step_p999,ms_step_max,steps_over_deadline,keeps_realtime,failed\n";
  for (const auto& r : rows) {
    const auto& d = r.d;
    o << r.knob << "," << r.value << "," << r.baseline << "," << r.reference << "," << d.tets << "," << d.vertices
      << "," << num(d.dt) << "," << d.steps << "," << num(d.ms_step) << "," << num(d.med.detect) << ","
      << num(d.med.depth) << "," << num(d.med.penalty) << "," << num(d.med.stage3) << "," << num(d.med.stage4) << ","
      << num(d.med.integrate) << "," << num(d.med.model.rotate) << "," << num(d.med.model.assemble) << ","
      << num(d.med.model.solve) << "," << num(d.med.contact()) << "," << num(d.ms_mean) << "," << num(r.cost()) << ","
      << num(d.cg_mean) << "," << num(r.force_err) << "," << num(r.disp_err) << "," << num(d.max_depth) << ","
      << num(r.jump) << "," << d.tunnelling << "," << r.pareto << "," << num(d.ms_p99) << "," << num(d.ms_p999) << ","
      << num(d.ms_max) << "," << d.over_deadline << "," << d.keeps_realtime() << ",\"" << (d.failed.empty() ? "" : "diverged")
      << "\"\n";
  }
  return o.str();
}



// study.md's opening: what halving the error of the scene's settings costs, and the cheapest
// setting within 5 % of the reference — or that none is.
namespace {

// "×1.25 the time", said to be inside the run's noise when the scene's settings run twice differed
// by more than that (noise: |repeat / first − 1|, NaN when not measured).
std::string cost_text(double ratio, double noise) {
  char b[160];
  std::snprintf(b, sizeof b, "×%.2f the time", ratio);
  std::string o = b;
  if (std::isfinite(noise) && std::abs(ratio - 1.0) <= noise) {
    std::snprintf(b, sizeof b, " (inside this run's noise of ±%.0f %%: not a measured cost)", 100.0 * noise);
    o += b;
  }
  return o;
}

std::string plain_answer(const std::vector<Row>& rows, bool by_disp, double noise) {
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
    std::snprintf(b, sizeof b, "Halving the %s of the scene's settings (%.3g) costs %s: %s, at %.3g. ",
                  err.c_str(), e0, cost_text(half->cost() / c0, noise).c_str(), name(*half).c_str(),
                  half->error(by_disp));
  } else {
    std::snprintf(b, sizeof b,
                  "No single knob halves the %s of the scene's settings (%.3g); the most accurate row, %s, reaches "
                  "%.3g at %s. ",
                  err.c_str(), e0, name(*best).c_str(), best->error(by_disp), cost_text(best->cost() / c0, noise).c_str());
  }
  o += b;
  if (close) {
    std::snprintf(b, sizeof b, "The cheapest setting within 5 %% of the reference is %s (%.3g, %s).",
                  name(*close).c_str(), close->error(by_disp), cost_text(close->cost() / c0, noise).c_str());
  } else {
    std::snprintf(b, sizeof b, "No setting comes within 5 %% of the reference (the closest: %s, %.3g).",
                  name(*best).c_str(), best->error(by_disp));
  }
  return o + b +
         " One knob changes at a time; the time is the mean wall time per simulated ms (see the noise line below).\n\n";
}

// The most accurate row that keeps real time here, and how far the reference is from it.
std::string realtime_answer(const std::vector<Row>& rows, bool by_disp) {
  const Row* best = nullptr;
  const Row* ref = !rows.empty() && rows[0].reference ? &rows[0] : nullptr;
  for (const auto& r : rows)
    if (!r.reference && r.d.keeps_realtime() && std::isfinite(r.error(by_disp)) &&
        (!best || r.error(by_disp) < best->error(by_disp)))
      best = &r;
  char b[512];
  std::string o = "**Real time on this machine** (no step over its Δt at p99.9, none over 2Δt): ";
  if (best) {
    std::snprintf(b, sizeof b, "the most accurate row that keeps it is `%s` = %s%s (%s error %.3g; p99 %.3g, max %.3g ms "
                  "against Δt %.3g ms). ", best->knob.c_str(), best->value.c_str(), best->baseline ? " (the scene's)" : "",
                  by_disp ? "displacement" : "force", best->error(by_disp), best->d.ms_p99, best->d.ms_max, best->d.dt * 1e3);
  } else {
    std::snprintf(b, sizeof b, "no row keeps it. ");
  }
  o += b;
  if (ref && ref->d.dt > 0) {
    std::snprintf(b, sizeof b, "The reference's p99 step is %.3g ms, ×%.3g its Δt. ", ref->d.ms_p99,
                  ref->d.ms_p99 / (ref->d.dt * 1e3));
    o += b;
  }
  return o + "A longer Δt keeps the deformation in time only beside the haptic loop (`run --haptic-rate`), which "
             "gives the force at the device's rate between steps.\n\n";
}

// Pareto front over distinct configurations: cost against the chosen error.
void mark_pareto(std::vector<Row>& rows, bool by_disp) {
  {
    std::vector<double> c, e;
    // The reference is what the errors are measured against, not a candidate.
    for (const auto& r : rows) c.push_back(r.cost()), e.push_back(r.reference ? NAN : r.error(by_disp));
    const auto front = analysis::pareto_front(c, e);
    for (size_t i = 0; i < rows.size(); ++i) rows[i].pareto = front[i];
  }
}

// Where and when the rows were measured (one machine, or which ones).
std::string measured_where(const ReportInfo& info) {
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
  return where;
}

// What each column means, after the answer and the reference.
void write_legend(std::ostringstream& md, const StudyPlan& plan, const ReportInfo& info, bool by_disp) {
  md << "Each row changes one knob from the scene's own settings (marked *scene*).\n\n"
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
        "force error | displacement error | max depth (mm) | jump | Pareto | p99 / max step (ms) | real time |\n"
     << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|:-:|---:|:-:|\n";
}

void write_table(std::ostringstream& md, const std::vector<Row>& rows) {
  for (const auto& r : rows) {
    char b[768], fe[32] = "—", de[32] = "—";  // the reference's own errors are zero by definition
    if (!r.reference) {
      std::snprintf(fe, sizeof fe, "%.3g", r.force_err);
      std::snprintf(de, sizeof de, "%.3g", r.disp_err);
    }
    const sim::PhaseTimes& m = r.d.med.model;
    std::snprintf(
        b, sizeof b,
        "| %s | %s%s | %d | %.3g | %.3f | %.4f | %.3f / %.3f / %.3f | %.1f | %.3f | %s | %s | %.3f | %.3g | %s | %.3g / %.3g | "
        "%s |\n",
        r.reference ? "**reference**" : r.knob.c_str(), r.reference ? "finest of every knob" : r.value.c_str(),
        r.baseline ? " *scene*" : "", r.d.tets, r.d.dt * 1e3, r.d.ms_step, r.d.med.contact(), m.rotate, m.assemble,
        m.solve, r.d.cg_mean, r.cost(), fe, de, r.d.max_depth * 1e3, r.jump, r.pareto ? "◆" : "", r.d.ms_p99,
        r.d.ms_max, r.d.keeps_realtime() ? "✓" : "");
    md << b;
    if (!r.d.failed.empty()) md << "|  | ↳ " << r.d.failed << " |  |  |  |  |  |  |  |  |  |  |  |  |  |  |\n";
  }
}

std::string study_md(const StudyPlan& plan, const std::vector<Row>& rows, const ReportInfo& info) {
  const bool by_disp = info.by_disp;
  const std::string where = measured_where(info);
  const Row* ref = rows.empty() || !rows[0].reference ? nullptr : &rows[0];
  std::ostringstream md;
  md << "# Accuracy against time: " << plan.name << "\n\n"
     << "Scene `" << plan.scene_as_given << "`, " << num(plan.duration) << " s simulated; " << where << ".\n\n";
  if (!info.missing.empty()) {
    md << "**Incomplete:** " << info.missing.size() << " of " << plan.jobs.size() << " jobs have no result (";
    for (size_t i = 0; i < info.missing.size(); ++i) md << (i ? ", " : "") << "job " << info.missing[i];
    md << "); their rows are left out" << (ref ? "" : " and, without the reference, no row has an error") << ".\n\n";
  }
  const double noise = std::isfinite(info.repeat_cost) && info.first_cost > 0
                          ? std::abs(info.repeat_cost / info.first_cost - 1.0)
                          : NAN;
  md << plain_answer(rows, by_disp, noise) << realtime_answer(rows, by_disp);
  md << "Reference: the finest setting of every knob (" << plan.ref_desc << ")";
  if (ref) md << ": " << ref->d.tets << " tets, " << num(ref->d.ms_mean) << " ms per step (mean)";
  md << ". ";
  // Knobs the reference sets finer but the study did not sweep: every row's error includes theirs.
  std::string unswept;
  std::stringstream refs(plan.ref_desc);
  for (std::string item; std::getline(refs, item, ',');) {
    const std::string knob = item.substr(item.find_first_not_of(' '), item.find(' ', item.find_first_not_of(' ')) -
                                                                         item.find_first_not_of(' '));
    bool swept = false;
    for (const auto& k : plan.knobs) swept |= k.name == knob;
    if (!swept && !knob.empty()) unswept += (unswept.empty() ? "`" : ", `") + knob + "`";
  }
  if (!unswept.empty())
    md << "**Error floor:** the reference takes every knob at its finest, and this study does not sweep " << unswept
       << ": where their finest is not the scene's value, their share of the error is in every row, and no row "
          "can go below it. ";
  write_legend(md, plan, info, by_disp);
  write_table(md, rows);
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
  return md.str();
}

#ifdef SOFTCONTACT_HAVE_RENDER
render::Plot accuracy_plot(const StudyPlan& plan, const std::vector<Row>& rows, bool by_disp) {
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
  return pl;
}
#endif

}  // namespace

void write_reports(const StudyPlan& plan, std::vector<Row>& rows, const ReportInfo& info, const fs::path& out,
                   bool images, const std::string& backend) {
  mark_pareto(rows, info.by_disp);
  sim::write_file_atomic((out / "study.csv").string(), csv_text(rows));
  sim::write_file_atomic((out / "study.md").string(), study_md(plan, rows, info));
#ifdef SOFTCONTACT_HAVE_RENDER
  if (images) write_plot(backend, accuracy_plot(plan, rows, info.by_disp), out / "accuracy_vs_time.png");
#else
  (void)images, (void)backend;
#endif
}

}  // namespace app
