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
#include "sim/io/atomic_file.hpp"
#include "sim/io/read_file.hpp"
#include "sim/mesh/embedding.hpp"
#include "sim/world.hpp"
#include "study_plan.hpp"
#include "study_report.hpp"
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
  std::vector<double> walls;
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
    walls.push_back(r.wall_ms);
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
  const analysis::StepTimeStats st = analysis::step_time_stats(walls, d.dt * 1e3);
  d.ms_p99 = st.p99, d.ms_p999 = st.p999, d.ms_max = st.max, d.over_deadline = st.over_deadline;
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
  const ResultStamp stamp{id, opt.job, plan.jobs[k].what};
  if (read_result(file, stamp, d, why)) {
    if (!opt.quiet) std::cerr << "softcontact: " << label << ": done already (" << file << ")\n";
    return 0;
  }
  if (scene_hash(sim::read_text_file(plan.scene, size_t(64) << 20), plan.scene) != plan.scene_hash)
    throw sim::InputError(plan.scene + ": the scene changed since the plan was written; write the plan again");
  const sim::Scene s = job_scene(plan, k, (fs::path(opt.plan) / "plan.json").string());
  if (!run_config(s, plan.sample_t, plan.jobs[k].fields, d)) {
    std::cerr << "softcontact: " << label << " interrupted; no result written (run it again)\n";
    return 1;
  }
  make_folder(fs::path(file).parent_path());
  sim::write_file_atomic(file, result_bytes(d, stamp));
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
    const ResultStamp stamp{id, static_cast<int>(k) + 1, plan.jobs[k].what};
    if (read_result(result_path(opt.collect, static_cast<int>(k)), stamp, d, why[k]))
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
