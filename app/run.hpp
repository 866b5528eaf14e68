// The `run` / `compare` command's state and phases (app/runner.cpp: the loop, the steps and the
// frames; app/run_output.cpp: the output folder, --resume, the contact sheet and run.json).
// Internal to those two files.
#pragma once
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/run_support.hpp"
#include "app/runner.hpp"
#include "app/writers/vtk_series.hpp"
#include "sim/haptic_loop.hpp"
#include "sim/snapshot.hpp"
#ifdef SOFTCONTACT_HAVE_RENDER
#include "render/context.hpp"
#include "render/png_writer.hpp"
#include "render/render_thread.hpp"
#include "render/renderer.hpp"
#include "render/video_encoder.hpp"
#endif

namespace app {

// One `run` or `compare`, in phases: the output folder (and the frames --resume keeps), each
// frame's steps for every method, the frame drawn on the render thread, the outputs written.
class Run {
 public:
  Run(const sim::Scene& s, const RunOptions& o) : scene(s), opt(o), out(o.out) {}

  int execute();

 private:
  bool drawing() const { return opt.images || !opt.video.empty(); }  // PNG frames, a video, or both
  // The folder, the run's signature and the resume marker; with --resume, how many frames are kept.
  void prepare_output();

  // --resume: the frames on disk that this run would render the same — contiguous from frame 0,
  // each a complete PNG, and each ending on the same step in both plans (every full frame when the
  // step counts differ; all of them when they agree).
  int frames_to_keep(int old_steps) const;
  static int frame_index(const std::string& name) {  // frame_00042.png -> 42
    return std::atoi(name.c_str() + 6);
  }

  // One track a method, and the forces CSVs' headers.
  void start_tracks();

  // Frames are drawn on a thread of their own (the next frame's steps run meanwhile) and encoded
  // on the writer's.
  void start_frames();

  // --sheet-frames, checked against the run's frames; by default four spread over the run
  // (the first and the last among them).
  std::vector<int> choose_sheet_frames() const;

  // One time step of every method still running (and, in haptic mode, its ticks up to the step's end).
  void step_all();

  // --realtime: sleeps until simulated time t is due on the wall clock (the first call sets t's origin).
  void pace_until(double t);
  // The step just taken: its wall time into the track's step_times.csv and counts; with --realtime,
  // a step that ended after it was due is said (at most once a second).
  void note_step_time(Track& tr);
  // The HUD's wall-clock line: the real-time factor so far and the late steps.
  std::string realtime_line(const Track& tr) const;
  // --realtime --haptic-rate: the haptic thread's ticks up to now into the track's forces.csv.
  void collect_haptic_ticks();

  // The frame's snapshots (one per track, shared by the VTK series, the contact sheet and the
  // render job) and its render job; a replayed frame (--resume) only fixes the camera.
  void draw_frame(int f, bool replay);

#ifdef SOFTCONTACT_HAVE_RENDER
  // --sheet: the chosen frames (rows) × the methods (columns), each cell labelled with its method
  // and time, at the scene's aspect ratio and 480 px wide (narrower when many methods).
  void write_sheet();
#endif

  // Every frame drawn (and pushed), then every frame written.
  void finish_frames();

  // Per-method outputs and run.json; the exit code. A write that fails (full disk) is reported
  // like any run failure.
  int write_outputs();
  // One method's forces CSVs written, and its record in run.json's "methods".
  nlohmann::json method_record(const Track& track);
  // run.json: what made the run, what it did (over every method) and what it wrote.
  nlohmann::json run_record(const nlohmann::json& methods);
  // A comparison's force plot and continuity table: the probe's feedback force, or without a
  // probe the net contact force on the first body of a body–body pair (fig. 4).
  void write_comparison();
  int exit_status() const;  // after run.json: says how the run ended

  const sim::Scene& scene;
  const RunOptions& opt;
  const std::filesystem::path out;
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
  sim::Clock::time_point t_start;
  std::optional<sim::Clock::time_point> rt_start;  // --realtime: the wall time simulated time rt_t0 was due
  double rt_t0 = 0;
  sim::Clock::time_point last_late_note{};
  // --realtime with --haptic-rate: the haptic loop on its own thread, its World built up front.
  std::unique_ptr<sim::World> haptic_shadow;
  std::unique_ptr<sim::HapticLoop> haptic_loop;
  double render_ms = 0, encode_ms = 0, total_ms = 0;
  int frames_done = 0, steps_done = 0;
  std::string error;
  bool stopped = false;
};

}  // namespace app
