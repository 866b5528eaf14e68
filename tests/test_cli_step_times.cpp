// Step time as an output: step_times.csv has a row a step and run.json's step_ms is its
// distribution against Δt; run --realtime paces the steps to the wall clock (checked loosely: it
// cannot finish before the simulated time has passed) and refuses what it cannot pace.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
const std::string kScenes = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/";
std::string tmp(const std::string& name) { return fresh_dir("cli_step_times", name); }

struct Rows {
  std::vector<std::string> head;
  std::vector<std::vector<double>> rows;
};
Rows read_csv(const std::string& path) {
  Rows r;
  std::istringstream in(slurp(path));
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> v;
    std::stringstream ss(l);
    for (std::string c; std::getline(ss, c, ',');) v.push_back(c);
    return v;
  };
  std::getline(in, line);
  r.head = split(line);
  while (std::getline(in, line)) {
    std::vector<double> v;
    for (const auto& c : split(line)) v.push_back(std::stod(c));
    r.rows.push_back(v);
  }
  return r;
}
}  // namespace

TEST(CliStepTimes, EveryStepsWallTimeAndItsDistributionAgainstTheDeadline) {
  const std::string out = tmp("fig4");
  const CliResult r = cli("run " + kScenes + "fig4_two_tumours.json --no-images -q --frames 6 --out " + out, out);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(slurp(out + "/run.json"));
  const json& s = j["step_ms"];
  const Rows csv = read_csv(out + "/" + s["csv"].get<std::string>());
  ASSERT_EQ(csv.head.front(), "step");
  ASSERT_EQ(csv.head[2], "wall_ms");
  ASSERT_EQ(static_cast<int>(csv.rows.size()), j["steps"].get<int>());
  EXPECT_EQ(s["steps"], j["steps"]);
  const size_t late_col = std::find(csv.head.begin(), csv.head.end(), "late") - csv.head.begin();
  ASSERT_LT(late_col, csv.head.size());
  long long late = 0;
  double mx = 0;
  for (size_t k = 0; k < csv.rows.size(); ++k) {
    EXPECT_EQ(csv.rows[k][0], double(k + 1));
    EXPECT_GT(csv.rows[k][2], 0.0);
    mx = std::max(mx, csv.rows[k][2]);
    late += csv.rows[k][late_col] > 0;
    EXPECT_EQ(csv.rows[k][late_col] > 0, csv.rows[k][2] > s["deadline_ms"].get<double>()) << k;
  }
  EXPECT_EQ(s["over_deadline"].get<long long>(), late);
  EXPECT_NEAR(s["max"].get<double>(), mx, 1e-3);  // the CSV's 4 decimals
  EXPECT_DOUBLE_EQ(s["deadline_ms"].get<double>(), j["params"]["simulation"]["dt"].get<double>() * 1e3);
  EXPECT_LE(s["p50"].get<double>(), s["p90"].get<double>());
  EXPECT_LE(s["p90"].get<double>(), s["p99"].get<double>());
  EXPECT_LE(s["p99"].get<double>(), s["p999"].get<double>());
  EXPECT_LE(s["p999"].get<double>(), s["max"].get<double>());
  EXPECT_FALSE(s.contains("realtime"));
}

TEST(CliStepTimes, RealtimePacesTheStepsToTheWallClock) {
  const std::string out = tmp("rt");
  const auto t0 = std::chrono::steady_clock::now();
  const CliResult r = cli("run " + kScenes + "fig5_force_continuity.json --realtime --no-images -q --frames 10 --out " + out, out);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(slurp(out + "/run.json"));
  const double sim_s = j["sim_time_s"].get<double>();
  EXPECT_GE(wall, 0.95 * sim_s) << "a paced run cannot end before its simulated time has passed";
  ASSERT_TRUE(j["step_ms"].contains("realtime"));
  EXPECT_GE(j["step_ms"]["realtime"]["late_steps"].get<long long>(), 0);
  EXPECT_GE(j["step_ms"]["realtime"]["max_behind_ms"].get<double>(), 0.0);
  // The same arithmetic as an unpaced run.
  const std::string plain = tmp("plain");
  ASSERT_EQ(cli("run " + kScenes + "fig5_force_continuity.json --no-images -q --frames 10 --out " + plain, plain).code, 0);
  EXPECT_EQ(slurp(out + "/forces.csv"), slurp(plain + "/forces.csv"));
  // What it cannot pace is bad input.
  const CliResult c = cli("compare " + kScenes + "fig5_force_continuity.json --realtime --no-images -q --out " + out, out + "_c");
  EXPECT_EQ(c.code, 2);
}

// In real time the haptic loop ticks on a thread of its own at its rate, against the latest state
// the steps published: every tick is made, in order, none against a state from after its own
// step; the steps themselves do the same arithmetic as an unpaced haptic run.
TEST(CliStepTimes, RealtimeHapticLoopTicksOnItsOwnThread) {
  const std::string out = tmp("rt_haptic"), plain = tmp("haptic_plain");
  const std::string args = "fig5_force_continuity.json --haptic-rate 1000 --no-images -q --frames 15 --out ";
  const CliResult r = cli("run " + kScenes + args + out + " --realtime", out);
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_EQ(cli("run " + kScenes + args + plain, plain).code, 0);
  const json j = json::parse(slurp(out + "/run.json"));
  const double sim_s = j["sim_time_s"].get<double>(), dt = 1e-3;
  const json& h = j["haptic"];
  EXPECT_EQ(h["thread"], "its own, paced to the wall clock");
  ASSERT_TRUE(h.contains("realtime"));
  EXPECT_GE(h["realtime"]["late_ticks"].get<long long>(), 0);
  const Rows f = read_csv(out + "/forces.csv");
  ASSERT_EQ(f.head, (std::vector<std::string>{"t", "fx", "fy", "fz", "f_mag", "n_probe_contacts", "max_depth",
                                              "deformation_t", "late_ms"}));
  ASSERT_EQ(static_cast<long>(f.rows.size()), std::lround(sim_s * 1000));  // every tick, 1 ms apart
  double last_state = 0, lag = 0;
  int touching = 0;
  for (size_t i = 0; i < f.rows.size(); ++i) {
    const double t = f.rows[i][0], state_t = f.rows[i][7], late = f.rows[i][8] * 1e-3;
    EXPECT_NEAR(t, 1e-3 * double(i + 1), 1e-9) << i;
    EXPECT_GE(late, 0.0) << i;
    // At the latest the state of the step that started when the tick ran (one Δt ahead of it).
    EXPECT_LE(state_t, t + late + dt + 1e-6) << i;
    EXPECT_GE(state_t, last_state) << i;
    last_state = state_t;
    lag += t - state_t;
    touching += f.rows[i][4] > 0;
  }
  EXPECT_GT(touching, 50) << "the probe touches within 0.5 s";
  // The state is as old as the steps are behind the wall clock (under a sanitizer they can be).
  const double behind = j["step_ms"]["realtime"]["max_behind_ms"].get<double>() * 1e-3;
  EXPECT_LT(lag / double(f.rows.size()), 0.02 + behind) << "ticks saw states 20 ms older on average than the steps' lag";
  EXPECT_EQ(slurp(out + "/forces_steps.csv"), slurp(plain + "/forces_steps.csv"));
}
