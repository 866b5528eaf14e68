// `softcontact diff` as a user's CI runs it: the regressions it must catch at its defaults on
// fig6 (another method, a softer tumour, another μ), the same run twice matching, run folders
// with frames on one side only, forces.csv and run.json compared within tolerances.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "cli_util.hpp"

namespace fs = std::filesystem;

namespace {
const std::string kFig6 = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig6_kidney_probe.json";

std::string tmp(const std::string& name) { return fresh_dir("cli_diff", name); }
size_t count_lines(const std::string& s) {
  std::stringstream ss(s);
  size_t n = 0;
  for (std::string l; std::getline(ss, l);) ++n;
  return n;
}

// fig6's first 12 frames (tumour A's press begins in frame 10), with the overrides given.
std::string render_fig6(const std::string& name, const std::string& extra) {
  const std::string out = tmp(name);
  const CliResult r = cli("run " + kFig6 + " --frames 12 -q --out " + out + " " + extra, out);
  EXPECT_EQ(r.code, 0) << name << ": " << r.err;
  return out;
}
}  // namespace

#ifdef SOFTCONTACT_HAVE_RENDER
TEST(CliDiff, CatchesTheContactRegressionsAtItsDefaults) {
  const std::string golden = render_fig6("golden", ""), again = render_fig6("again", "");
  const std::string f11 = "/frame_00011.png";
  CliResult r = cli("diff " + golden + " " + again, golden + "_same");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out.rfind("match: 12 frames, 0 differ", 0), 0u) << r.out;
  EXPECT_EQ(cli("diff " + golden + f11 + " " + again + f11, golden + "_same11").code, 0);
  struct Regression {
    const char* name;
    const char* overrides;
  };
  for (const Regression& g : {Regression{"intersected", "--method intersected"},
                              Regression{"soft_tumour", "--set /bodies/1/material/young_modulus=3000"},
                              Regression{"mu", "--set /simulation/response/mu=0.6"}}) {
    const std::string now = render_fig6(g.name, g.overrides);
    r = cli("diff " + golden + f11 + " " + now + f11, now + "_png");
    EXPECT_EQ(r.code, 1) << g.name << ": " << r.out;
    EXPECT_EQ(r.out.rfind("differ: ", 0), 0u) << r.out;
    // A global fraction of 0.2 % lets a regression that moves few pixels (a softer tumour) through:
    // hence the per-pixel default.
    if (std::string(g.name) == "soft_tumour") {
      EXPECT_EQ(cli("diff " + golden + f11 + " " + now + f11 + " --max-fraction 0.002", now + "_loose").code, 0);
    }
    // Folders: a line per differing frame, a diff image for each into --out, forces.csv compared.
    const std::string out = now + "_diffs";
    r = cli("diff " + golden + " " + now + " --out " + out, now + "_dir");
    EXPECT_EQ(r.code, 1) << g.name << ": " << r.out;
    EXPECT_NE(r.out.find("frame_00011.png: "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("forces.csv: "), std::string::npos) << r.out;
    EXPECT_TRUE(fs::exists(out + f11)) << g.name;
    size_t images = 0;
    for (const auto& e : fs::directory_iterator(out)) images += e.path().extension() == ".png";
    EXPECT_EQ(images + 2, count_lines(r.out)) << "one diff image per differing frame: " << r.out;
    r = cli("diff " + golden + "/forces.csv " + now + "/forces.csv", now + "_csv");
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_NE(r.out.find("first at line "), std::string::npos) << r.out;
    EXPECT_EQ(cli("diff " + golden + "/run.json " + now + "/run.json", now + "_json").code, 1) << g.name;
  }
  // The same run's forces.csv and run.json agree (wall times aside).
  EXPECT_EQ(cli("diff " + golden + "/forces.csv " + again + "/forces.csv", golden + "_csv").code, 0);
  r = cli("diff " + golden + "/run.json " + again + "/run.json", golden + "_json");
  EXPECT_EQ(r.code, 0) << r.out;
  // A frame missing on one side is a difference, not an error.
  fs::remove(again + "/frame_00005.png");
  r = cli("diff " + golden + " " + again, golden + "_missing");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("frame_00005.png: only in " + golden), std::string::npos) << r.out;
}
#endif

TEST(CliDiff, ForcesWithinTolerancesAndBadInput) {
  const std::string dir = tmp("csv");
  fs::create_directories(dir);
  std::ofstream(dir + "/a.csv") << "t,fx,n\n0.001,1.0,3\n0.002,2.0,4\n";
  std::ofstream(dir + "/b.csv") << "t,fx,n\n0.001,1.0000001,3\n0.002,2.0,4\n";
  std::ofstream(dir + "/c.csv") << "t,fx,n\n0.001,1.0,3\n0.002,2.5,4\n";
  std::ofstream(dir + "/short.csv") << "t,fx,n\n0.001,1.0,3\n";
  std::ofstream(dir + "/ragged.csv") << "t,fx,n\n0.001,1.0\n";
  CliResult r = cli("diff " + dir + "/a.csv " + dir + "/b.csv", dir + "/ab");
  EXPECT_EQ(r.code, 0) << r.out;  // 1e-7 within rtol 1e-6
  EXPECT_EQ(cli("diff " + dir + "/a.csv " + dir + "/b.csv --rtol 0 --atol 0", dir + "/ab0").code, 1);
  r = cli("diff " + dir + "/a.csv " + dir + "/c.csv", dir + "/ac");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("first at line 3 (t = 0.002), column fx: 2.0 against 2.5"), std::string::npos) << r.out;
  EXPECT_EQ(cli("diff " + dir + "/a.csv " + dir + "/c.csv --atol 0.6", dir + "/ac6").code, 0);
  r = cli("diff " + dir + "/a.csv " + dir + "/short.csv", dir + "/as");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("2 rows against 1"), std::string::npos) << r.out;
  for (const std::string& bad : {"/a.csv " + dir + "/ragged.csv", "/a.csv " + dir + "/none.csv", "/a.csv " + dir}) {
    r = cli("diff " + dir + bad, dir + "/bad");
    EXPECT_EQ(r.code, 2) << bad << ": " << r.err;
    EXPECT_EQ(count_lines(r.err), 1u) << r.err;
  }
  EXPECT_NE(
      cli("diff " + dir + "/a.csv " + dir + "/ragged.csv", dir + "/rg").err.find("ragged.csv:2: expected 3 columns"),
      std::string::npos);
  // A run.json is read as scene files are: a syntax error names its line, a duplicate key is refused.
  std::ofstream(dir + "/run_a.json") << "{\"format\": \"softcontact-run\", \"steps\": 3}\n";
  std::ofstream(dir + "/run_dup.json") << "{\"format\": \"softcontact-run\",\n \"steps\": 3,\n \"steps\": 4}\n";
  std::ofstream(dir + "/run_bad.json") << "{\"format\": \"softcontact-run\",\n \"steps\": }\n";
  for (const std::string bad : {"run_dup.json", "run_bad.json"}) {
    r = cli("diff " + dir + "/run_a.json " + dir + "/" + bad, dir + "/rj");
    EXPECT_EQ(r.code, 2) << bad << ": " << r.err;
    EXPECT_EQ(count_lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find(bad + ":"), std::string::npos) << r.err;
  }
  EXPECT_NE(cli("diff " + dir + "/run_a.json " + dir + "/run_dup.json", dir + "/rj").err.find("steps"),
            std::string::npos);
  EXPECT_NE(cli("diff " + dir + "/run_a.json " + dir + "/run_bad.json", dir + "/rj").err.find(":2"), std::string::npos);
}
