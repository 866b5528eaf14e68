#include "app/run.hpp"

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
#include <thread>

#include "app/writers/step_times.hpp"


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

int Run::execute() {
  if (opt.resume && !opt.video.empty())
    throw sim::InputError("--video: not with --resume (a video is encoded in one go; run again without --resume)");
  if (opt.resume && !opt.vtk.empty()) throw sim::InputError("--vtk: not with --resume (run again without --resume)");
  if (opt.methods.empty()) throw sim::InputError("--methods: expected at least one method");
  if (opt.haptic_rate > 0 && !scene.probe) throw sim::InputError("--haptic-rate: the scene has no probe");
  if (opt.realtime && (opt.resume || opt.methods.size() > 1))
    throw sim::InputError("--realtime: one method, without --resume");
  sheet_frames = choose_sheet_frames();  // bad input: before anything is written
  prepare_output();
  start_tracks();
  start_frames();
  progress.emplace(opt.quiet, frames, resume_from);
  if (resume_from > 0 && !opt.quiet)
    std::cerr << "softcontact: resuming: re-simulating the " << resume_from << " frames kept, then frames "
              << resume_from + 1 << "–" << frames << "\n";
  // The ParaView series starts from the state at t = 0 (as loaded), before the first frame's steps.
  for (size_t i = 0; i < vtk.size(); ++i) vtk[i]->write_frame(-1, sim::make_snapshot(tracks[i]->world, tracks[i]->last));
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
  collect_haptic_ticks();
  finish_frames();
  total_ms = ms_between(t_start, Clock::now());
  if (stopped || !error.empty()) progress->abort_line();
  return write_outputs();
}

void Run::start_tracks() {
  for (auto m : opt.methods) tracks.push_back(std::make_unique<Track>(scene, m));
  for (auto& tr : tracks)  // a comparison: one series a method, in a folder of its own
    if (!opt.vtk.empty())
      vtk.push_back(
          std::make_unique<VtkSeries>(opt.compare ? (fs::path(opt.vtk) / tr->name).string() : opt.vtk, scene));
  dt = scene.world.dt;
  if (opt.realtime && opt.haptic_rate > 0)  // the haptic thread's own World of the same scene
    haptic_shadow = std::unique_ptr<sim::World>(new sim::World(sim::build_world(scene, opt.methods[0])));
  frames = scene.frames();
  spf = scene.steps_per_frame();
  steps = scene.run_steps();
  haptic = opt.haptic_rate > 0;
  csv_bodies = pair_bodies(scene);
  for (auto& tr : tracks) {
    if (haptic) {
      tr->csv << "t,fx,fy,fz,f_mag,n_probe_contacts,max_depth,deformation_t" << (opt.realtime ? ",late_ms\n" : "\n");
      tr->steps_csv << csv_header(scene);
    } else {
      tr->csv << csv_header(scene);
    }
  }
}

void Run::start_frames() {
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

void Run::step_all() {
  for (auto& tr : tracks) {
    if (!tr->failed.empty()) continue;
    try {
      // Haptic loop (offline): every tick up to the end of this step, against the latest deformation.
      const double t_end = tr->world.time() + dt;
      while (haptic && !opt.realtime && static_cast<double>(tr->next_tick) / opt.haptic_rate <= t_end + 1e-9 * dt) {
        const double th = static_cast<double>(tr->next_tick++) / opt.haptic_rate;
        add_haptic_tick(*tr, th, tr->world.probe_feedback(th), tr->world.time());
      }
      if (opt.realtime) pace_until(tr->world.time());  // each step starts when it is due
      if (haptic_shadow)  // real time: the haptic loop ticks on its own thread from now on
        haptic_loop = std::make_unique<sim::HapticLoop>(std::move(haptic_shadow), opt.haptic_rate, *rt_start, rt_t0);
      tr->last = tr->world.step();
      if (haptic_loop) haptic_loop->publish(tr->world);
      note_step_time(*tr);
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
    tr->nets.clear();
    for (int b : csv_bodies) tr->nets.push_back(net_response(tr->world, b));
    (haptic ? tr->steps_csv : tr->csv) << csv_row(r, frame_now, tr->world, tr->nets);
    if (!csv_bodies.empty()) tr->pair_f.push_back(tr->nets[0]);
    tr->history.push(tr->fmag.back());
  }
}

void Run::pace_until(double t) {
  if (!rt_start) {
    rt_start = Clock::now();
    rt_t0 = t;
  }
  std::this_thread::sleep_until(*rt_start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(t - rt_t0)));
}

void Run::collect_haptic_ticks() {
  if (!haptic_loop) return;
  Track& tr = *tracks[0];
  try {
    for (const sim::HapticLoop::Tick& tk : haptic_loop->finish(tr.world.time())) {
      add_haptic_tick(tr, tk.t, tk.sample, tk.state_t, tk.late_ms);
      tr.late_ticks += tk.late_ms >= 1e3 / opt.haptic_rate;
      tr.max_tick_late_ms = std::max(tr.max_tick_late_ms, tk.late_ms);
    }
  } catch (const sim::NumericalError& e) {
    if (error.empty()) error = std::string("numerical failure: haptic loop: ") + e.what();
  }
  haptic_loop.reset();
}

void Run::note_step_time(Track& tr) {
  const sim::StepReport& r = tr.last;
  const double deadline = dt * 1e3;
  double behind = 0;
  if (rt_start) {  // --realtime: how far this step ended after it was due
    behind = std::max(0.0, ms_between(*rt_start) - (r.t - rt_t0) * 1e3);
    if (behind > 0 && !opt.quiet && ms_between(last_late_note) > 1000) {  // said at once, at most once a second
      progress->abort_line();
      std::fprintf(stderr, "softcontact: realtime: step %d (t = %.3f s) ended %.2f ms late; %lld late so far\n",
                   r.step, r.t, behind, tr.late + 1);
      last_late_note = Clock::now();
    }
  }
  tr.late += rt_start ? behind > 0 : r.wall_ms > deadline;
  tr.max_behind_ms = std::max(tr.max_behind_ms, behind);
  tr.step_ms.push_back(r.wall_ms);
  append_step_times(tr.times_csv, r, deadline, behind);
}

std::string Run::realtime_line(const Track& tr) const {
  const double wall = ms_between(*rt_start), sim_ms = (tr.world.time() - rt_t0) * 1e3;
  char s[96];
  std::snprintf(s, sizeof s, "real time x%.2f   late %lld of %zu steps", wall > 0 ? sim_ms / wall : 1.0, tr.late,
                tr.step_ms.size());
  return s;
}

void Run::draw_frame(int f, bool replay) {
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
        if (rt_start) panels[i].hud.timing = realtime_line(*tracks[i]);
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

void Run::finish_frames() {
  for (auto& v : vtk) {
    try {
      v->finish();
    } catch (const std::runtime_error& e) {
      if (error.empty()) error = std::string("output: ") + e.what();
    }
  }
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

int run_scene(const sim::Scene& scene, const RunOptions& opt) { return Run(scene, opt).execute(); }

}  // namespace app
