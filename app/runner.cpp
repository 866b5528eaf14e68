#include "runner.hpp"

#include "report.hpp"
#include "run_support.hpp"
#include "version.hpp"
#include "writers/step_report.hpp"
#include "writers/vtk_series.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "sim/base/atomic_file.hpp"
#include "sim/base/read_file.hpp"
#include "sim/mesh/mesh_io.hpp"
#include "sim/snapshot.hpp"
#ifdef SOFTCONTACT_HAVE_RENDER
#include "render/context.hpp"
#include "render/png_writer.hpp"
#include "render/render_thread.hpp"
#include "render/renderer.hpp"
#include "render/video_encoder.hpp"
#endif

namespace app {
namespace fs = std::filesystem;
using nlohmann::json;
using sim::Clock;
using sim::ms_between;

namespace {
volatile std::sig_atomic_t g_interrupted = 0;
void on_sigint(int) { g_interrupted = 1; }

}  // namespace

void install_interrupt_handler() {
  std::signal(SIGINT, on_sigint);
  std::signal(SIGTERM, on_sigint);
  std::signal(SIGHUP, on_sigint);
}
bool interrupted() { return g_interrupted != 0; }

namespace {

// One `run` or `compare`, in phases: the output folder (and the frames --resume keeps), each
// frame's steps for every method, the frame drawn on the render thread, the outputs written.
class Run {
 public:
  Run(const sim::Scene& s, const RunOptions& o) : scene(s), opt(o), out(o.out) {}

  int execute() {
    if (opt.resume && !opt.video.empty())
      throw sim::InputError("--video: not with --resume (a video is encoded in one go; run again without --resume)");
    if (opt.resume && !opt.vtk.empty()) throw sim::InputError("--vtk: not with --resume (run again without --resume)");
    if (opt.methods.empty()) throw sim::InputError("--methods: expected at least one method");
    if (opt.haptic_rate > 0 && !scene.probe) throw sim::InputError("--haptic-rate: the scene has no probe");
    sheet_frames = choose_sheet_frames();  // bad input: before anything is written
    prepare_output();
    start_tracks();
    start_frames();
    progress.emplace(opt.quiet, frames, resume_from);
    if (resume_from > 0 && !opt.quiet)
      std::cerr << "softcontact: resuming: re-simulating the " << resume_from << " frames kept, then frames "
                << resume_from + 1 << "–" << frames << "\n";
    t_start = Clock::now();
    try {
      for (int f = 0; f < frames && !stopped; ++f) {
        const bool replay = f < resume_from;  // --resume: this frame is on disk already
        // Every frame spf steps, the last what remains of the run (a run steps to its end).
        frame_now = f;
        for (int k = 0; k < spf && steps_done < steps; ++k) {
          step_all();
          ++steps_done;
        }
        draw_frame(f, replay);
        ++frames_done;
        if (!replay) progress->update(frames_done, tracks[0]->world.time());
        if (interrupted()) stopped = true;
      }
    } catch (const sim::NumericalError& e) {
      error = std::string("numerical failure: ") + e.what();
    } catch (const std::runtime_error& e) {  // a frame could not be written (full disk, I/O error)
      error = std::string("output: ") + e.what();
    }
    finish_frames();
    total_ms = ms_between(t_start, Clock::now());
    if (stopped || !error.empty()) progress->abort_line();
    return write_outputs();
  }

 private:
  bool drawing() const { return opt.images || !opt.video.empty(); }  // PNG frames, a video, or both
  // The folder, the run's signature and the resume marker; with --resume, how many frames are kept.
  void prepare_output() {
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

  // --resume: the frames on disk that this run would render the same — contiguous from frame 0,
  // each a complete PNG, and each ending on the same step in both plans (every full frame when the
  // step counts differ; all of them when they agree).
  int frames_to_keep(int old_steps) const {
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
  static int frame_index(const std::string& name) {  // frame_00042.png -> 42
    return std::atoi(name.c_str() + 6);
  }

  // One track a method, and the forces CSVs' headers.
  void start_tracks() {
    for (auto m : opt.methods) tracks.push_back(std::make_unique<Track>(scene, m));
    for (auto& tr : tracks)  // a comparison: one series a method, in a folder of its own
      if (!opt.vtk.empty())
        vtk.push_back(
            std::make_unique<VtkSeries>(opt.compare ? (fs::path(opt.vtk) / tr->name).string() : opt.vtk, scene));
    dt = scene.world.dt;
    frames = scene.frames();
    spf = scene.steps_per_frame();
    steps = scene.run_steps();
    haptic = opt.haptic_rate > 0;
    csv_bodies = pair_bodies(scene);
    for (auto& tr : tracks) {
      if (haptic) {
        tr->csv << "t,fx,fy,fz,f_mag,n_probe_contacts,max_depth,deformation_t\n";
        tr->steps_csv << csv_header(scene);
      } else {
        tr->csv << csv_header(scene);
      }
    }
  }

  // Frames are drawn on a thread of their own (the next frame's steps run meanwhile) and encoded
  // on the writer's.
  void start_frames() {
#ifdef SOFTCONTACT_HAVE_RENDER
    if (drawing() || !opt.sheet.empty()) {
      renderer = std::make_unique<render::RenderThread>(opt.backend);
      static_cast<sim::DrawOptions&>(ro) = scene.render;
      // Comparisons: a near-square grid, so each panel keeps the scene's aspect ratio (2×2 for four).
      const int n = static_cast<int>(opt.methods.size());
      ro.columns = n <= 2 ? n : static_cast<int>(std::ceil(std::sqrt(double(n))));
    }
    if (drawing()) {
      writer = std::make_unique<render::PngWriter>(4);
      if (!opt.video.empty()) {
        video = std::make_unique<render::VideoEncoder>(opt.video, ro.width, ro.height, scene.render.fps);
        writer->set_video(video.get());
      }
    }
#else
    if (drawing() || !opt.sheet.empty())
      throw sim::InputError("this build has no renderer: use --no-images (and no --video or --sheet)");
#endif
  }

  // --sheet-frames, checked against the run's frames; by default four spread over the run
  // (the first and the last among them).
  std::vector<int> choose_sheet_frames() const {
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

  // One time step of every method still running (and, in haptic mode, its ticks up to the step's end).
  void step_all() {
    for (auto& tr : tracks) {
      if (!tr->failed.empty()) continue;
      try {
        // Haptic loop: every tick up to the end of this step, against the latest deformation.
        const double t_end = tr->world.time() + dt;
        while (haptic && static_cast<double>(tr->next_tick) / opt.haptic_rate <= t_end + 1e-9 * dt) {
          const double th = static_cast<double>(tr->next_tick++) / opt.haptic_rate;
          const sim::HapticSample hs = tr->world.probe_feedback(th);
          tr->haptic_ms.push_back(hs.ms);
          tr->haptic_f.push_back(hs.force);
          char hl[256];
          std::snprintf(hl, sizeof hl, "%.6f,%.9g,%.9g,%.9g,%.9g,%d,%.9g,%.6f\n", th, hs.force.x(), hs.force.y(),
                        hs.force.z(), hs.force.norm(), hs.n_contacts, hs.max_depth, tr->world.time());
          tr->csv << hl;
        }
        tr->last = tr->world.step();
      } catch (const sim::NumericalError& e) {
        tr->failed = e.what();
        if (!opt.compare) throw;  // the run fails, and says so once
        if (!opt.quiet) {
          progress->abort_line();
          std::cerr << "softcontact: method " << tr->name << " stopped: " << e.what() << "\n";
        }
        continue;
      }
      const sim::StepReport& r = tr->last;
      tr->ms += r.ms;
      const sim::Vec3& F = r.probe_force;
      if (!F.allFinite()) ++tr->nan_count;
      tr->max_depth = std::max(tr->max_depth, r.max_depth);
      tr->last_depth = r.max_depth;
      tr->summary.add(r);
      tr->t.push_back(r.t);
      tr->f.push_back(F);
      tr->fmag.push_back(F.norm());
      (haptic ? tr->steps_csv : tr->csv) << csv_row(r, frame_now, tr->world, csv_bodies);
      if (!csv_bodies.empty()) tr->pair_f.push_back(net_response(tr->world, csv_bodies[0]));
      tr->history.push(tr->fmag.back());
    }
  }

  // The frame's snapshots (one per track, shared by the VTK series, the contact sheet and the
  // render job) and its render job; a replayed frame (--resume) only fixes the camera.
  void draw_frame(int f, bool replay) {
    const bool for_vtk = !vtk.empty() && !replay;
    const bool for_sheet = std::find(sheet_frames.begin(), sheet_frames.end(), f) != sheet_frames.end();
#ifdef SOFTCONTACT_HAVE_RENDER
    const bool for_frame = drawing() && !(replay && camera);
#else
    const bool for_frame = false;
#endif
    if (!for_vtk && !for_sheet && !for_frame) return;
    std::vector<sim::FrameSnapshot> snaps;
    for (auto& tr : tracks) snaps.push_back(sim::make_snapshot(tr->world, tr->last));
    for (size_t i = 0; i < vtk.size() && for_vtk; ++i)
      if (tracks[i]->failed.empty()) vtk[i]->write_frame(f, snaps[i]);
#ifdef SOFTCONTACT_HAVE_RENDER
    if (for_sheet) sheet.push_back({f, snaps});
    if (for_frame) {
      for (size_t i = 0; i < tracks.size(); ++i)
        for (const auto& b : snaps[i].bodies) tracks[i]->nan_count += (!b.x.array().isFinite()).count();
      const int cols = std::max(1, ro.columns), rows = (static_cast<int>(tracks.size()) + cols - 1) / cols;
      const double aspect = (double(ro.width) / cols) / (double(ro.height) / rows);
      if (!camera) camera = render::scene_camera(scene.render.camera, scene.render, snaps[0], aspect);
      if (!replay) {  // a replayed frame only needed the camera
        std::vector<render::Panel> panels(tracks.size());
        for (size_t i = 0; i < tracks.size(); ++i) {
          panels[i].camera = *camera;
          if (opt.compare)
            panels[i].label = tracks[i]->failed.empty() ? tracks[i]->name : tracks[i]->name + " (diverged, stopped)";
          panels[i].hud = tracks[i]->history.hud(scene.name, tracks[i]->name);
        }
        // render_ms is written by the render thread only, and read after its finish().
        renderer->post([snaps = std::move(snaps), panels = std::move(panels),
                        path = opt.images ? (out / frame_name(f)).string() : std::string(), ro = &ro,
                        writer = writer.get(), render_ms = &render_ms](render::Renderer& R) mutable {
          for (size_t i = 0; i < panels.size(); ++i) panels[i].frame = &snaps[i];
          const auto r0 = Clock::now();
          render::Image img = writer->spare();
          R.render_into(panels, *ro, img);
          *render_ms += ms_between(r0, Clock::now());
          writer->push(path, std::move(img));
        });
      }
    }
#else
    (void)f;
#endif
  }

#ifdef SOFTCONTACT_HAVE_RENDER
  // --sheet: the chosen frames (rows) × the methods (columns), each cell labelled with its method
  // and time, at the scene's aspect ratio and 480 px wide (narrower when many methods).
  void write_sheet() {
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

  // Every frame drawn (and pushed), then every frame written.
  void finish_frames() {
#ifdef SOFTCONTACT_HAVE_RENDER
    if (writer) {
      try {
        renderer->finish();  // every frame drawn (and pushed), then every frame written
      } catch (const std::runtime_error& e) {
        if (error.empty()) error = std::string("output: ") + e.what();
      }
      try {
        writer->finish();
      } catch (const std::runtime_error& e) {
        if (error.empty()) error = std::string("output: ") + e.what();
      }
      encode_ms = writer->encode_ms();
      if (video) {  // the frames drawn so far, also after an interruption or a numerical failure
        try {
          video->finish();
        } catch (const std::runtime_error& e) {
          if (error.empty()) error = std::string("output: ") + e.what();
        }
      }
    }
#endif
  }

  // Per-method outputs and run.json; the exit code. A write that fails (full disk) is reported
  // like any run failure.
  int write_outputs() {
    try {
      json methods = json::array();
      std::vector<Continuity> cont;
      for (auto& tr : tracks) {
        cont.push_back(force_continuity(tr->f));
        const Continuity& c = cont.back();
        const std::string csv_name = opt.compare ? "forces_" + tr->name + ".csv" : "forces.csv";
        sim::write_file_atomic((out / csv_name).string(), tr->csv.str());
        json hj = nullptr;
        if (haptic) {
          const std::string steps_name = opt.compare ? "forces_steps_" + tr->name + ".csv" : "forces_steps.csv";
          sim::write_file_atomic((out / steps_name).string(), tr->steps_csv.str());
          double mx = 0;
          for (double v : tr->haptic_ms) mx = std::max(mx, v);
          const Continuity hc = force_continuity(tr->haptic_f);
          hj = {{"rate_hz", opt.haptic_rate},
                {"samples", tr->haptic_ms.size()},
                {"forces_csv", csv_name},
                {"steps_csv", steps_name},
                {"ms_median", analysis::median(tr->haptic_ms)},
                {"ms_max", mx},
                {"force_continuity",
                 {{"max_jump_N", hc.max_jump}, {"rms_jump_N", hc.rms_jump}, {"mean_force_N", hc.mean_force}}}};
        }
        methods.push_back(
            {{"method", tr->name},
             {"haptic", hj},
             {"forces_csv", csv_name},
             {"steps", tr->world.steps()},
             {"sim_time_s", tr->world.time()},
             {"wall_ms", times_json(tr->ms, render_ms / tracks.size(), encode_ms / tracks.size(), tr->ms.total())},
             {"max_residual_penetration_m", tr->last_depth},
             {"max_penetration_m", tr->max_depth},
             {"force_conservation_error", tr->summary.conservation_error},
             {"nan_count", tr->nan_count},
             {"probe_tunnelling_steps", static_cast<long long>(tr->summary.probe_tunnelling)},
             {"depth_fallbacks", static_cast<long long>(tr->summary.depth_fallbacks)},
             {"momentum_capped", static_cast<long long>(tr->summary.momentum_capped)},
             {"step_report", step_summary_json(tr->summary)},
             {"state_hash", hex64(tr->world.state_hash())},
             {"diverged", tr->failed.empty() ? json(nullptr) : json(tr->failed)},
             {"force_continuity",
              {{"max_jump_N", c.max_jump}, {"rms_jump_N", c.rms_jump}, {"mean_force_N", c.mean_force}}}});
      }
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

      // A comparison's force plot and continuity table: the probe's feedback force, or without a
      // probe the net contact force on the first body of a body–body pair (fig. 4).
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
          const render::Rgb palette[] = {
              {0.85f, 0.1f, 0.1f}, {0.1f, 0.35f, 0.85f}, {0.1f, 0.6f, 0.2f}, {0.6f, 0.3f, 0.7f}};
          for (size_t i = 0; i < tracks.size(); ++i) {
            render::Plot::Series se;
            se.name = tracks[i]->name;
            se.color = palette[i % 4];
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
    if (!error.empty()) {
      std::cerr << "softcontact: run failed: " << error << " (" << (out / "run.json").string() << ")\n";
      return 1;
    }
    if (stopped) {
      std::cerr << "softcontact: interrupted after " << frames_done << " frames; " << (out / "run.json").string()
                << " says so; continue it with the same command line and --resume\n";
      return 1;
    }
    if (!opt.quiet)
      std::cerr << "softcontact: " << frames_done << " frames, " << steps_done << " steps in "
                << static_cast<long>(total_ms) << " ms → " << out.string() << "\n";
    return 0;
  }

  const sim::Scene& scene;
  const RunOptions& opt;
  const fs::path out;
  std::string signature;
  int resume_from = 0;
  std::vector<std::unique_ptr<Track>> tracks;
  std::vector<std::unique_ptr<VtkSeries>> vtk;  // --vtk: one series a track
  double dt = 0;
  int frames = 0, spf = 0, steps = 0;
  int frame_now = 0;            // the frame the steps being taken are drawn in
  std::vector<int> csv_bodies;  // forces.csv's per-body columns (pair_bodies)
  bool haptic = false;
#ifdef SOFTCONTACT_HAVE_RENDER
  // The render thread is destroyed first (declared last), as its jobs push to the writer, which
  // feeds the video.
  std::unique_ptr<render::VideoEncoder> video;
  std::unique_ptr<render::PngWriter> writer;
  std::unique_ptr<render::RenderThread> renderer;
  render::RenderOptions ro;
  std::optional<render::Camera> camera;
  struct SheetRow {
    int frame;
    std::vector<sim::FrameSnapshot> snaps;  // one per track
  };
  std::vector<SheetRow> sheet;  // --sheet: the chosen frames' snapshots
#endif
  std::vector<int> sheet_frames;
  std::optional<Progress> progress;
  Clock::time_point t_start;
  double render_ms = 0, encode_ms = 0, total_ms = 0;
  int frames_done = 0, steps_done = 0;
  std::string error;
  bool stopped = false;
};

}  // namespace

int run_scene(const sim::Scene& scene, const RunOptions& opt) { return Run(scene, opt).execute(); }

}  // namespace app
