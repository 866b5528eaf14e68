// `run` and `compare`: simulate a scene with one or several response methods, render frames
// side by side, and write forces CSVs, run.json and (compare) the force-continuity figure.
// In: a loaded Scene and RunOptions. Out: files in opt.out, each written atomically.
// Invariants: the worlds are independent (same scene, different method); Ctrl-C or SIGTERM ends
// the loop after the current frame, and the files then say interrupted = true; --resume
// re-simulates the completed frames (bitwise deterministic) and renders the rest.
#pragma once
#include <stdexcept>
#include <string>
#include <vector>

#include "app/analysis/metrics.hpp"
#include "sim/io/scene.hpp"

namespace app {

struct RunOptions {
  std::string out = "out/run";
  std::string backend = "osmesa";
  std::vector<sim::Method> methods;  // one = `run`, several = `compare`
  bool compare = false;
  bool images = true;  // false: no PNG frames (with no video either: simulate and write CSV/JSON only)
  std::string video;   // .mp4/.webm/.gif: the frames encoded by ffmpeg (render/video_encoder.hpp)
  std::string vtk;     // a folder: the bodies as a ParaView time series (app/writers/vtk_series.hpp)
  std::string sheet;   // a .png: a contact sheet of sheet_frames (rows) × methods (columns)
  std::vector<int> sheet_frames;  // 0-based; empty = four spread over the run
  bool quiet = false;
  bool resume = false;  // continue the interrupted run in `out` from its last complete frame
  int threads_hint = 0;
  double haptic_rate = 0;              // Hz; > 0: the decoupled haptic loop (forces.csv at this rate)
  bool realtime = false;  // pace the steps (and haptic ticks) to the wall clock; say when one is late
  std::string command_line;            // as typed, for run.json
  std::vector<std::string> overrides;  // every override applied to the scene file, in order
};

// The output folder cannot be created or written: the run fails (exit code 1), it is not bad input.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Returns the process exit code: 0 done, 1 run failed or interrupted.
int run_scene(const sim::Scene& scene, const RunOptions& opt);

using analysis::Continuity;
using analysis::force_continuity;

void install_interrupt_handler();
bool interrupted();

}  // namespace app
