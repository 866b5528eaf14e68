// What `run` and `compare` keep per method, their progress line, and the small pieces of their
// output files (names, headers, the run.json time block, the continuity table).
#pragma once
#include <unistd.h>

#include <cstdio>
#include <deque>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "app/analysis/metrics.hpp"
#include "render/force_history.hpp"
#include "sim/io/scene.hpp"

namespace app {

using sim::Clock;
using sim::ms_between;

// One method's simulation and what it records.
struct Track {
  Track(const sim::Scene& s, sim::Method m)
      : method(m), name(sim::method_name(m)), world(sim::build_world(s, m)), history(s.world.dt) {}
  sim::Method method;
  std::string name;
  sim::World world;
  std::ostringstream csv;
  std::vector<double> t, fmag;    // per step: time, |F|
  std::vector<sim::Vec3> f;       // per step: feedback force (N)
  std::vector<sim::Vec3> pair_f;  // per step: net contact force on the first pair body (N), see pair_bodies
  sim::StageTimes ms;
  double max_depth = 0, last_depth = 0;
  long long nan_count = 0;
  sim::StepSummary summary;      // the steps' reports, field by field (run.json's "step_report")
  std::vector<sim::Vec3> nets;   // this step's net contact force on each pair body (N)
  render::ForceHistory history;  // |F| per step over the HUD window
  sim::StepReport last;
  std::ostringstream steps_csv;     // haptic mode: the per-step rows (forces_steps.csv)
  long long next_tick = 1;          // haptic mode: index of the next tick (t = k / rate)
  std::vector<double> haptic_ms;    // wall time per haptic evaluation
  std::vector<sim::Vec3> haptic_f;  // haptic force per tick (N)
  std::string failed;               // non-empty: this method diverged and stopped (its message)
  std::vector<double> step_ms;      // per step: its wall time (StepReport::wall_ms)
  analysis::StepTimeStats step_stats;  // of step_ms against Δt, once the run ends (run.json and stderr)
  std::string times_csv;            // step_times.csv (app/writers/step_times.hpp)
  long long late = 0;               // steps over their deadline so far (--realtime: ended after due)
  double max_behind_ms = 0;         // --realtime: the latest a step ended after it was due
  long long late_ticks = 0;         // --realtime haptic thread: ticks that started a period or more late
  double max_tick_late_ms = 0;      // … and the latest start
};

class Progress {
 public:
  // `first`: frames kept by --resume, re-simulated before the first update (not counted in the ETA).
  Progress(bool quiet, int frames, int first = 0)
      : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0), frames_(frames), first_(first) {}
  void update(int done, double sim_t) {
    if (quiet_) return;
    if (!started_) t0_ = Clock::now(), started_ = true, next_pct_ = frames_ > 0 ? 100 * first_ / frames_ : 0;
    const double el = ms_between(t0_, Clock::now()) / 1000.0;
    const int fresh = done - first_;
    const double eta = fresh > 1 ? el / (fresh - 1) * (frames_ - done) : 0;
    if (tty_) {
      const int width = 30, filled = frames_ > 0 ? width * done / frames_ : width;
      std::fprintf(stderr, "\r[%s%s] frame %d/%d  t = %.3f s  ETA %.0f s ", std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), done, frames_, sim_t, eta);
      if (done == frames_) std::fprintf(stderr, "\n");
    } else {
      const int pct = frames_ > 0 ? 100 * done / frames_ : 100;
      if (pct >= next_pct_ || done == frames_) {
        std::fprintf(stderr, "softcontact: frame %d/%d (%d%%), t = %.3f s, ETA %.0f s\n", done, frames_, pct, sim_t,
                     eta);
        next_pct_ = pct + 10;
      }
    }
  }
  void abort_line() {
    if (!quiet_ && tty_) std::fprintf(stderr, "\n");
  }

 private:
  bool quiet_, tty_, started_ = false;
  int frames_, first_, next_pct_ = 0;
  Clock::time_point t0_;
};

std::string hex64(uint64_t h);
nlohmann::json times_json(const sim::StageTimes& s, double render_ms, double encode_ms, double total_ms);
std::string frame_name(int f);  // frame_00042.png
// forces.csv: one row per step. The probe's feedback force, the step report's fields
// (app/writers/step_report.hpp), the frame the step is drawn in, the probe's position (0 without one) and, for each body in a
// body–body pair (pair_bodies), the net contact response force on it.
std::vector<int> pair_bodies(const sim::Scene& s);
std::string csv_header(const sim::Scene& s);
sim::Vec3 net_response(const sim::World& w, int body);  // Σ of the body's contact response forces (N)
// nets: the net contact response on each pair body (pair_bodies), computed once a step.
std::string csv_row(const sim::StepReport& r, int frame, const sim::World& w, const std::vector<sim::Vec3>& nets);
// Haptic mode: one tick (time th, its sample, the simulated time of the state it saw and, paced
// to the wall clock, how late it started) into the track's forces.csv row, force and time series.
void add_haptic_tick(Track& tr, double th, const sim::HapticSample& hs, double state_t, double late_ms = -1);
// force_continuity.csv of a comparison: one row a method.
void write_continuity(const std::vector<std::unique_ptr<Track>>& tracks, const std::vector<analysis::Continuity>& cont,
                      const std::filesystem::path& out);

}  // namespace app
