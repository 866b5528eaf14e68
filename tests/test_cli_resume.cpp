// A run's length: it steps to the scene's end (the last frame after what remains), and --resume
// extends or shortens a run with another --frames, keeping only frames this run would render the
// same and re-rendering a kept frame something else truncated — the images bit for bit a fresh run's.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
const std::string kFig5 = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig5_force_continuity.json";
const std::string kSmall = " --width 160 --height 90 -q";
std::string tmp(const std::string& name) { return fresh_dir("cli_resume", name); }
std::string frame(int f) {
  char b[32];
  std::snprintf(b, sizeof b, "/frame_%05d.png", f);
  return b;
}
int frames_on_disk(const std::string& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().filename().string().rfind("frame_", 0) == 0;
  return n;
}
json run_json(const std::string& dir) { return json::parse(slurp(dir + "/run.json")); }

// `run` of fig5 with `args` into a fresh folder (or, resume, into `dir` as it is).
json run(const std::string& dir, const std::string& args) {
  const CliResult r = cli("run " + kFig5 + " --out " + dir + " " + args + kSmall, dir + "_log");
  EXPECT_EQ(r.code, 0) << args << ": " << r.err;
  return run_json(dir);
}
void expect_same_run(const std::string& a, const std::string& b, int frames) {
  EXPECT_EQ(run_json(a)["state_hash"], run_json(b)["state_hash"]);
  EXPECT_EQ(slurp(a + "/forces.csv"), slurp(b + "/forces.csv"));
  EXPECT_EQ(frames_on_disk(a), frames);
  EXPECT_EQ(frames_on_disk(b), frames);
  for (int f = 0; f < frames; ++f) EXPECT_EQ(slurp(a + frame(f)), slurp(b + frame(f))) << frame(f);
}
}  // namespace

TEST(CliResume, ARunStepsToTheScenesEnd) {
  // fig5: 2 s at dt = 1 ms and 30 fps, 33 steps a frame: 61 frames, the last after 20 steps.
  const std::string d = tmp("end");
  const json j = run(d, "--no-images");
  EXPECT_EQ(j["steps"], 2000);
  EXPECT_NEAR(j["sim_time_s"].get<double>(), 2.0, 1e-9);  // t accumulates dt
  EXPECT_EQ(j["frames_planned"], 61);
  EXPECT_EQ(j["steps_planned"], 2000);
  // --frames overrides the duration: 4 frames of 33 steps.
  EXPECT_EQ(run(tmp("frames"), "--no-images --frames 4")["steps"], 132);
}

TEST(CliResume, AnotherFrameCountExtendsOrShortensTheRun) {
  const std::string ref8 = tmp("ref8"), ref3 = tmp("ref3"), d = tmp("d");
  run(ref8, "--frames 8");
  run(ref3, "--frames 3");
  run(d, "--frames 4");
  const auto kept = fs::last_write_time(d + frame(3));
  json j = run(d, "--frames 8 --resume");
  EXPECT_EQ(j["resumed_from_frame"], 4);
  EXPECT_EQ(j["frames_written"], 8);
  EXPECT_EQ(fs::last_write_time(d + frame(3)), kept) << "a kept frame was rendered again";
  expect_same_run(d, ref8, 8);
  // Shorter: the frames past the new end are removed.
  j = run(d, "--frames 3 --resume");
  EXPECT_EQ(j["resumed_from_frame"], 3);
  EXPECT_EQ(j["frames_written"], 3);
  expect_same_run(d, ref3, 3);
}

TEST(CliResume, ATruncatedOrPartialFrameIsRenderedAgain) {
  const std::string ref = tmp("ref"), d = tmp("t");
  run(ref, "--frames 8");
  run(d, "--frames 8");
  fs::resize_file(d + frame(5), fs::file_size(d + frame(5)) / 2);  // something else truncated it
  json j = run(d, "--frames 8 --resume");
  EXPECT_EQ(j["resumed_from_frame"], 5);
  expect_same_run(d, ref, 8);
  // A 0.3 s run ends on a partial frame (10 frames: 9 of 33 steps, then 3); extended to 12 full
  // frames it keeps the 9 full ones only, since the tenth now shows step 330, not 300.
  const std::string s = tmp("short"), ref12 = tmp("ref12");
  j = run(s, "--set /simulation/duration=0.3");
  EXPECT_EQ(j["steps"], 300);
  EXPECT_EQ(j["frames_written"], 10);
  run(ref12, "--frames 12 --set /simulation/duration=0.3");
  j = run(s, "--frames 12 --set /simulation/duration=0.3 --resume");
  EXPECT_EQ(j["resumed_from_frame"], 9);
  expect_same_run(s, ref12, 12);
}
