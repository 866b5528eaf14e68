// What made a run: --version, and run.json's version, command line, overrides and whole resolved
// scene — enough that `softcontact run OUT/run.json` re-makes the run bit for bit, from anywhere.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>

#include "cli_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
const std::string kScenes = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/";
std::string tmp(const std::string& name) { return fresh_dir("cli_prov", name); }
}  // namespace

TEST(CliProvenance, VersionNamesTheReleaseAndTheCommit) {
  const std::string t = tmp("version");
  const CliResult r = cli("--version", t);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::regex_match(
      r.out,
      std::regex(R"(softcontact \d+\.\d+\.\d+ \((commit [0-9a-f]{12}(-dirty)?|not built from a git checkout)\)\n)")))
      << r.out;
}

TEST(CliProvenance, RunJsonRemakesTheRunBitForBit) {
  const std::string a = tmp("a"), b = tmp("b"), elsewhere = tmp("elsewhere");
  CliResult r = cli(
      "run " + kScenes +
          "fig6_kidney_probe.json --frames 12 --width 320 --height 180 --set /simulation/response/mu=0.4 -q --out " + a,
      a);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(slurp(a + "/run.json"));
  EXPECT_EQ(j["format"], "softcontact-run");
  const std::string version = cli("--version", a + "_v").out, commit = j["version"]["commit"];
  EXPECT_EQ(version.rfind("softcontact " + j["version"]["softcontact"].get<std::string>() + " (", 0), 0u) << version;
  if (!commit.empty()) { EXPECT_NE(version.find("commit " + commit + ")"), std::string::npos) << version; }
  EXPECT_NE(j["command_line"].get<std::string>().find("run " + kScenes + "fig6_kidney_probe.json --frames 12"),
            std::string::npos);
  EXPECT_EQ(j["overrides"], json::array({"/simulation/response/mu=0.4", "/render/frames=12", "/render/width=320",
                                         "/render/height=180"}));
  const json& doc = j["scene_document"];
  ASSERT_EQ(doc["bodies"].size(), 3u);
  EXPECT_EQ(doc["bodies"][1]["material"]["young_modulus"], 30000);
  EXPECT_EQ(doc["bodies"][0]["mesh"]["shape"], "kidney");
  EXPECT_EQ(doc["simulation"]["response"]["mu"], 0.4);
  EXPECT_TRUE(doc["probe"]["path"].contains("keys"));
  ASSERT_EQ(j["meshes"].size(), 3u);
  EXPECT_EQ(j["meshes"][0]["tets"], 10433);
  EXPECT_EQ(j["meshes"][0]["hash"].get<std::string>().size(), 16u);
  // Re-made from the run.json alone, moved to another folder.
  fs::create_directories(elsewhere);
  fs::copy_file(a + "/run.json", elsewhere + "/run.json");
  r = cli("run " + elsewhere + "/run.json -q --out " + b, b);
  ASSERT_EQ(r.code, 0) << r.err;
  const json k = json::parse(slurp(b + "/run.json"));
  EXPECT_EQ(k["state_hash"], j["state_hash"]);
  EXPECT_EQ(k["scene_document"], j["scene_document"]);
  EXPECT_EQ(slurp(b + "/forces.csv"), slurp(a + "/forces.csv"));
  int frames = 0;
  for (const auto& e : fs::directory_iterator(a))
    if (e.path().extension() == ".png") {
      EXPECT_EQ(slurp(e.path().string()), slurp(b + "/" + e.path().filename().string())) << e.path();
      ++frames;
    }
  EXPECT_EQ(frames, 12);
  EXPECT_EQ(cli("diff " + a + "/run.json " + b + "/run.json", b + "_diff").code, 0);
}

TEST(CliProvenance, ARunWhoseMeshFileChangedIsRefused) {
  const std::string d = tmp("mesh"), out = tmp("mesh_out"), again = tmp("mesh_again");
  fs::create_directories(d);
  ASSERT_EQ(cli("mesh --shape sphere --h 0.004 --out " + d + "/ball", d + "/m").code, 0);
  std::ofstream(d + "/scene.json") << R"({"bodies": [{"name": "ball", "mesh": {"file": "ball.node"},
    "material": {"young_modulus": 20000, "poisson_ratio": 0.3, "density": 1000}}],
    "probe": {"radius": 0.004, "path": {"keys": [{"t": 0, "p": [0, 0, 0.02]}, {"t": 0.05, "p": [0, 0, 0.008]}]}},
    "simulation": {"duration": 0.05}})";
  CliResult r = cli("run " + d + "/scene.json --no-images -q --out " + out, out);
  ASSERT_EQ(r.code, 0) << r.err;
  // From another folder: the mesh file resolves against the scene's folder, recorded in run.json.
  r = cli("run " + out + "/run.json --no-images -q --out " + again, again);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(slurp(again + "/run.json"))["state_hash"], json::parse(slurp(out + "/run.json"))["state_hash"]);
  // The mesh file replaced by another mesh: the run cannot be re-made, and says why.
  ASSERT_EQ(cli("mesh --shape sphere --h 0.005 --out " + d + "/ball", d + "/m2").code, 0);
  r = cli("run " + out + "/run.json --no-images -q --out " + again + "2", again + "2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/meshes/0/hash: body 'ball' now meshes to "), std::string::npos) << r.err;
}
