#include <algorithm>
#include <cmath>
#include <iostream>

#include "app/report.hpp"
#include "app/run.hpp"
#include "app/version.hpp"
#include "app/writers/step_report.hpp"
#include "app/writers/step_times.hpp"
#include "sim/io/atomic_file.hpp"
#include "sim/io/read_file.hpp"

namespace app {
namespace fs = std::filesystem;
using nlohmann::json;

void Run::prepare_output() {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out))
    throw OutputError("--out " + opt.out + ": cannot create the output folder" +
                      (ec ? " (" + ec.message() + ")" : ""));
  // The run's signature: scene (with every override and default), methods, outputs. --resume
  // continues only a run with the same signature.
  // The frame count and duration are left out: --resume with another --frames extends or
  // shortens the run (frame k does not depend on how many follow it).
  json sig_scene = scene.normalized;
  sig_scene["render"].erase("frames");
  sig_scene["simulation"].erase("duration");
  json sig_doc = {{"scene", sig_scene},
                  {"methods", json::array()},
                  {"images", opt.images},
                  {"backend", opt.backend},
                  {"compare", opt.compare}};
  for (auto m : opt.methods) sig_doc["methods"].push_back(sim::method_name(m));
  if (opt.haptic_rate > 0) sig_doc["haptic_rate"] = opt.haptic_rate;
  const std::string sig_text = sig_doc.dump();
  signature = hex64(sim::fnv1a(sig_text.data(), sig_text.size()));
  const fs::path marker = out / "resume.json";
  if (opt.resume) {
    json mk;
    try {
      mk = json::parse(sim::read_text_file(marker.string(), 1 << 20));
    } catch (const std::exception&) {
      throw sim::InputError(marker.string() +
                            ": expected the marker of an earlier run in this folder (start it without --resume)");
    }
    if (!mk.is_object() || mk.value("signature", std::string()) != signature)
      throw sim::InputError(
          marker.string() +
          ": the run in this folder was made with another scene, overrides or methods; expected the same command line");
    if (opt.images) resume_from = frames_to_keep(mk.value("steps_planned", 0));
    // Frames past those kept are another plan's (or damaged): rendered again, or not at all.
    for (const auto& e : fs::directory_iterator(out, ec)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("frame_", 0) == 0 && e.path().extension() == ".png" && frame_index(n) >= resume_from)
        fs::remove(e.path(), ec);
    }
  } else {
    // Stale frames of an earlier run would mix with this one's.
    for (const auto& e : fs::directory_iterator(out, ec))
      if (e.path().filename().string().rfind("frame_", 0) == 0 && e.path().extension() == ".png")
        fs::remove(e.path(), ec);
  }
  // Also proves the folder is writable before any work is done.
  try {
    sim::write_file_atomic(marker.string(), json({{"signature", signature},
                                                  {"scene", scene.file},
                                                  {"methods", sig_doc["methods"]},
                                                  {"frames_planned", scene.frames()},
                                                  {"steps_planned", scene.run_steps()}})
                                                    .dump(2) +
                                                "\n");
  } catch (const std::runtime_error& e) {
    throw OutputError(std::string("cannot write to the output folder: ") + e.what());
  }
}

int Run::frames_to_keep(int old_steps) const {
  const int spf_now = scene.steps_per_frame(), steps_now = scene.run_steps();
  const int limit = old_steps == steps_now ? scene.frames() : std::min(old_steps, steps_now) / spf_now;
  int keep = 0;
  std::error_code ec;
  for (; keep < limit; ++keep) {
    const fs::path f = out / frame_name(keep);
    if (!fs::is_regular_file(f, ec)) break;
#ifdef SOFTCONTACT_HAVE_RENDER
    try {
      (void)render::read_png(f.string());  // a frame truncated by something else is rendered again
    } catch (const std::exception&) { break; }
#endif
  }
  return keep;
}

std::vector<int> Run::choose_sheet_frames() const {
  if (!opt.sheet_frames.empty() && opt.sheet.empty())
    throw sim::InputError("--sheet-frames: expected --sheet FILE.png as well");
  if (opt.sheet.empty()) return {};
  const fs::path sp(opt.sheet);
  std::error_code ec;
  if (sp.extension() != ".png")
    throw sim::InputError("--sheet " + opt.sheet + ": expected a file name ending in .png");
  if (!fs::is_directory(sp.parent_path().empty() ? fs::path(".") : sp.parent_path(), ec))
    throw sim::InputError("--sheet " + opt.sheet + ": expected an existing folder for it");
  std::vector<int> r = opt.sheet_frames;
  const int frames = scene.frames();
  if (r.empty())
    for (int k = 0; k < std::min(4, frames); ++k) r.push_back(frames <= 4 ? k : k * (frames - 1) / 3);
  for (int f : r)
    if (f < 0 || f >= frames)
      throw sim::InputError("--sheet-frames: expected frame indices from 0 to " + std::to_string(frames - 1) +
                            ", found " + std::to_string(f));
  std::sort(r.begin(), r.end());
  r.erase(std::unique(r.begin(), r.end()), r.end());
  if (r.size() > 16) throw sim::InputError("--sheet-frames: expected at most 16 frames");
  return r;
}

#ifdef SOFTCONTACT_HAVE_RENDER
void Run::write_sheet() {
  if (opt.sheet.empty() || sheet.empty()) return;
  const int cols = static_cast<int>(tracks.size()), rows = static_cast<int>(sheet.size());
  const int cw = std::max(160, std::min(480, 8192 / cols));
  const int ch =
      std::max(90, std::min(static_cast<int>(std::lround(double(cw) * ro.height / ro.width)), 8192 / rows));
  render::RenderOptions so = ro;
  so.hud = false;  // the labels only
  so.columns = cols;
  so.width = cw * cols;
  so.height = ch * rows;
  so.point_size = std::max(4.0, ro.point_size * cw / (double(ro.width) / std::max(1, ro.columns)));
  const render::Camera cam =
      render::scene_camera(scene.render.camera, scene.render, sheet[0].snaps[0], double(cw) / ch);
  std::vector<render::Panel> panels;
  for (const SheetRow& row : sheet)
    for (int i = 0; i < cols; ++i) {
      render::Panel p;
      p.frame = &row.snaps[i];
      p.camera = cam;
      char lab[160];
      std::snprintf(lab, sizeof lab, "%s   t = %.3f s (frame %d)", tracks[i]->name.c_str(), row.snaps[i].t,
                    row.frame);
      p.label = lab;
      panels.push_back(std::move(p));
    }
  render::write_png(opt.sheet, renderer->call([&](render::Renderer& R) { return R.render(panels, so); }));
}
#endif

int Run::write_outputs() {
  try {
    json methods = json::array();
    for (auto& tr : tracks) {
      tr->step_stats = analysis::step_time_stats(tr->step_ms, dt * 1e3);
      methods.push_back(method_record(*tr));
    }
    json j = run_record(methods);
    write_comparison();
#ifdef SOFTCONTACT_HAVE_RENDER
    write_sheet();
    if (!opt.sheet.empty()) j["sheet"] = {{"file", opt.sheet}, {"frames", sheet_frames}};
#endif
    j["resumed_from_frame"] = resume_from;
    sim::write_file_atomic((out / "run.json").string(), j.dump(2) + "\n");
  } catch (const std::runtime_error& e) {
    std::cerr << "softcontact: run failed: " << (error.empty() ? "" : error + "; ") << "output: " << e.what() << "\n";
    return 1;
  }
  return exit_status();
}

int Run::exit_status() const {
  if (!error.empty()) {
    std::cerr << "softcontact: run failed: " << error << " (" << (out / "run.json").string() << ")\n";
    return 1;
  }
  if (stopped) {
    std::cerr << "softcontact: interrupted after " << frames_done << " frames; " << (out / "run.json").string()
              << " says so; continue it with the same command line and --resume\n";
    return 1;
  }
  if (!opt.quiet) {
    std::cerr << "softcontact: " << frames_done << " frames, " << steps_done << " steps in "
              << static_cast<long>(total_ms) << " ms → " << out.string() << "\n";
    for (const auto& tr : tracks) {  // each method's steps against their deadline, as run.json's step_ms
      const analysis::StepTimeStats& st = tr->step_stats;
      char b[256];
      std::snprintf(b, sizeof b, "softcontact: %s: step p50 %.3g, p99 %.3g, max %.3g ms; %lld of %lld over Δt = %.3g ms\n",
                    tr->name.c_str(), st.p50, st.p99, st.max, st.over_deadline, st.steps, st.deadline_ms);
      std::cerr << b;
    }
  }
  return 0;
}

json Run::method_record(const Track& track) {
  const Continuity c = force_continuity(track.f);
  const std::string csv_name = opt.compare ? "forces_" + track.name + ".csv" : "forces.csv";
  sim::write_file_atomic((out / csv_name).string(), track.csv.str());
  const std::string times_name = opt.compare ? "step_times_" + track.name + ".csv" : "step_times.csv";
  sim::write_file_atomic((out / times_name).string(), step_times_header() + track.times_csv);
  json step_ms = step_ms_json(track.step_stats);
  step_ms["csv"] = times_name;
  if (opt.realtime) step_ms["realtime"] = {{"late_steps", track.late}, {"max_behind_ms", track.max_behind_ms}};
  json hj = nullptr;
  if (haptic) {
    const std::string steps_name = opt.compare ? "forces_steps_" + track.name + ".csv" : "forces_steps.csv";
    sim::write_file_atomic((out / steps_name).string(), track.steps_csv.str());
    double mx = 0;
    for (double v : track.haptic_ms) mx = std::max(mx, v);
    const Continuity hc = force_continuity(track.haptic_f);
    hj = {{"rate_hz", opt.haptic_rate},
          {"samples", track.haptic_ms.size()},
          {"forces_csv", csv_name},
          {"steps_csv", steps_name},
          {"ms_median", analysis::median(track.haptic_ms)},
          {"ms_max", mx},
          {"thread", opt.realtime ? "its own, paced to the wall clock" : "the stepping thread, between steps"},
          {"force_continuity",
           {{"max_jump_N", hc.max_jump}, {"rms_jump_N", hc.rms_jump}, {"mean_force_N", hc.mean_force}}}};
    // A tick late by a period or more missed its slot on the device.
    if (opt.realtime) hj["realtime"] = {{"late_ticks", track.late_ticks}, {"max_late_ms", track.max_tick_late_ms}};
  }
  return {{"method", track.name},
       {"haptic", hj},
       {"forces_csv", csv_name},
       {"steps", track.world.steps()},
       {"sim_time_s", track.world.time()},
       {"wall_ms", times_json(track.ms, render_ms / tracks.size(), encode_ms / tracks.size(), track.ms.total())},
       {"step_ms", step_ms},
       {"max_residual_penetration_m", track.last_depth},
       {"max_penetration_m", track.max_depth},
       {"force_conservation_error", track.summary.conservation_error},
       {"nan_count", track.nan_count},
       {"probe_tunnelling_steps", static_cast<long long>(track.summary.probe_tunnelling)},
       {"depth_fallbacks", static_cast<long long>(track.summary.depth_fallbacks)},
       {"momentum_capped", static_cast<long long>(track.summary.momentum_capped)},
       {"step_report", step_summary_json(track.summary)},
       {"state_hash", hex64(track.world.state_hash())},
       {"diverged", track.failed.empty() ? json(nullptr) : json(track.failed)},
       {"force_continuity",
        {{"max_jump_N", c.max_jump}, {"rms_jump_N", c.rms_jump}, {"mean_force_N", c.mean_force}}}};
}

json Run::run_record(const json& methods) {
  sim::StageTimes sum;
  for (auto& tr : tracks) sum += tr->ms;
  json j;
  const Track& first = *tracks[0];
  std::string mnames;
  for (auto& tr : tracks) mnames += (mnames.empty() ? "" : ",") + tr->name;
  j["format"] = sim::kRunFormat;
  j["version"] = {{"softcontact", version()}, {"commit", commit()}};
  j["command_line"] = opt.command_line;
  j["overrides"] = opt.overrides;
  j["scene"] = scene.file;
  j["scene_name"] = scene.name;
  // The whole resolved scene: `softcontact run OUT/run.json` re-makes this run from it.
  j["scene_document"] = scene.normalized;
  {
    std::error_code ec;
    const fs::path dir = fs::absolute(fs::path(scene.file).parent_path(), ec);
    j["scene_dir"] = ec ? std::string(".") : dir.lexically_normal().string();
  }
  j["meshes"] = json::array();
  for (const auto& b : scene.bodies)
    j["meshes"].push_back({{"body", b.name},
                           {"vertices", b.mesh.V.rows()},
                           {"tets", b.mesh.T.rows()},
                           {"hash", hex64(sim::mesh_hash(b.mesh))}});
  j["method"] = mnames;
  j["params"] = {{"simulation", scene.normalized["simulation"]}, {"render", scene.normalized["render"]}};
  j["steps"] = first.world.steps();
  j["sim_time_s"] = first.world.time();
  j["wall_ms"] = times_json(sum, render_ms, encode_ms, total_ms);
  double resid = 0, cons = 0;
  long long nans = 0;
  for (auto& tr : tracks)
    resid = std::max(resid, tr->last_depth), cons = std::max(cons, tr->summary.conservation_error), nans += tr->nan_count;
  j["max_residual_penetration_m"] = resid;
  j["force_conservation_error"] = cons;
  j["nan_count"] = nans;
  const long long tunnelling = static_cast<long long>(first.summary.probe_tunnelling);
  j["probe_tunnelling_steps"] = tunnelling;
  j["depth_fallbacks"] = static_cast<long long>(first.summary.depth_fallbacks);
  j["momentum_capped"] = static_cast<long long>(first.summary.momentum_capped);
  j["step_report"] = step_summary_json(first.summary);
  if (tunnelling > 0 && !opt.quiet)
    std::cerr << "softcontact: warning: the probe moved more than its radius in " << tunnelling
              << " steps (contacts can be missed; use a smaller dt or a slower path)\n";
  j["state_hash"] = hex64(first.world.state_hash());
  j["interrupted"] = stopped;
  // The frames on disk: those kept by --resume and those the writer linked in (after a full
  // disk, not the ones it failed to write).
  long long written = 0;
#ifdef SOFTCONTACT_HAVE_RENDER
  if (writer) written = writer->frames_written();
#endif
  j["frames_written"] = opt.images ? resume_from + written : 0;
  j["frames_planned"] = frames;
  j["steps_planned"] = steps;
  j["backend"] = drawing() ? opt.backend : "none";
#ifdef SOFTCONTACT_HAVE_RENDER
  if (video) j["video"] = {{"file", opt.video}, {"frames", video->frames()}, {"fps", scene.render.fps}};
#endif
  if (!vtk.empty()) j["vtk"] = vtk.size() == 1 ? json(vtk[0]->pvd()) : json(opt.vtk);
  if (!error.empty()) j["error"] = error;
  if (opt.compare || tracks.size() > 1) j["methods"] = methods;
  if (haptic) j["haptic"] = methods[0]["haptic"];
  j["step_ms"] = methods[0]["step_ms"];  // the first method's (each method's in "methods")
  return j;
}

void Run::write_comparison() {
  const bool pair_plot = !scene.probe && !csv_bodies.empty();
  if (opt.compare && (scene.probe || pair_plot)) {
    std::vector<Continuity> pc;
    for (auto& tr : tracks) pc.push_back(scene.probe ? force_continuity(tr->f) : force_continuity(tr->pair_f));
    write_continuity(tracks, pc, out);
#ifdef SOFTCONTACT_HAVE_RENDER
    if (renderer) {
      render::Plot pl;
      const std::string what =
          scene.probe ? "probe feedback force |F|" : "net contact force |F| on " + scene.bodies[csv_bodies[0]].name;
      char dts[32];
      std::snprintf(dts, sizeof dts, "%.3g", dt * 1e3);
      pl.title = scene.name + ": " + what + " per time step (dt = " + dts + " ms)";
      pl.xlabel = "t (s)";
      pl.ylabel = "|F| (N)";
      for (size_t i = 0; i < tracks.size(); ++i) {
        render::Plot::Series se;
        se.name = tracks[i]->name;
        se.color = kPalette[i % kColors];
        se.x = tracks[i]->t;
        if (scene.probe) se.y = tracks[i]->fmag;
        else
          for (const sim::Vec3& F : tracks[i]->pair_f) se.y.push_back(F.norm());
        pl.series.push_back(std::move(se));
      }
      write_plot_files(pl, out / "force_continuity.png",
                       renderer->call([&](render::Renderer& R) { return R.plot(pl, 1200, 600); }));
    }
#endif
  }
}

}  // namespace app
