// The CLI end to end, as users run it: each shipped scene for a few frames, run.json and
// forces.csv contents, compare outputs, bad input → exit 2 with one line, diff, Ctrl-C.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <set>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
const std::string kScenes = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/";
std::string tmp(const std::string& name) { return fresh_dir("cli", name); }
void testutil_write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  std::string l;
  while (std::getline(ss, l)) v.push_back(l);
  return v;
}
void expect_run_json(const json& j, int steps) {
  for (const char* k : {"scene", "method", "params", "steps", "sim_time_s", "wall_ms", "max_residual_penetration_m",
                        "force_conservation_error", "nan_count", "state_hash", "interrupted"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const char* k : {"detect", "depth", "penalty", "stage3", "stage4", "integrate", "render", "encode", "total"})
    EXPECT_TRUE(j["wall_ms"].contains(k)) << k;
  for (const char* k : {"rotate", "assemble", "solve"}) EXPECT_TRUE(j["wall_ms"]["integrate_phases"].contains(k)) << k;
  EXPECT_EQ(j["steps"], steps);
  EXPECT_EQ(j["nan_count"], 0);
  EXPECT_EQ(j["interrupted"], false);
  EXPECT_LT(j["force_conservation_error"].get<double>(), 1e-9);
  EXPECT_EQ(j["state_hash"].get<std::string>().size(), 16u);
}
}  // namespace

namespace {
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> v;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) v.push_back(c);
  return v;
}
}  // namespace

TEST(Cli, RunEachShippedSceneForAFewFrames) {
  struct S {
    const char* file;
    int steps_per_frame;
  };
  for (S s : {S{"fig4_two_tumours.json", 33}, S{"fig5_force_continuity.json", 33}, S{"fig6_kidney_probe.json", 33}}) {
    const std::string out = tmp(s.file);
    const CliResult r = cli("run " + kScenes + s.file + " --frames 3 --no-images --quiet --out " + out, out);
    ASSERT_EQ(r.code, 0) << s.file << ": " << r.err;
    const json j = json::parse(slurp(out + "/run.json"));
    expect_run_json(j, 3 * s.steps_per_frame);
    const auto rows = lines(slurp(out + "/forces.csv"));
    ASSERT_EQ(rows.size(), size_t(3 * s.steps_per_frame + 1)) << s.file;
    // fig4 (a body–body pair) adds the net contact force on each of its two bodies.
    const bool pair = std::string(s.file) == "fig4_two_tumours.json";
    EXPECT_EQ(rows[0], std::string("t,fx,fy,fz,f_mag,n_colliding,n_border,n_stage4,max_depth,conservation_error,"
                                   "torque_error,momentum_capped,n_self,depth_fallbacks,probe_tunnelling,"
                                   "bodies_integrated,solver_iterations,max_residual,frame,px,py,pz") +
                           (pair ? ",tumour_a_fx,tumour_a_fy,tumour_a_fz,tumour_b_fx,tumour_b_fy,tumour_b_fz" : ""));
    EXPECT_EQ(std::count(rows[1].begin(), rows[1].end(), ','), pair ? 27 : 21);
    // The frame column: the first frame's steps, then the last frame's.
    EXPECT_EQ(split_csv(rows[1])[18], "0");
    EXPECT_EQ(split_csv(rows.back())[18], "2");
    if (pair) {  // the two bodies' net contact forces are equal and opposite (stages 3–4 conserve it)
      for (size_t k = 1; k < rows.size(); k += 17) {
        const auto v = split_csv(rows[k]);
        for (int c = 0; c < 3; ++c) {
          const double a = std::stod(v[22 + c]), b = std::stod(v[25 + c]);
          EXPECT_NEAR(a, -b, 1e-9 * (1 + std::abs(a))) << rows[k];
        }
      }
      EXPECT_GT(std::abs(std::stod(split_csv(rows[1])[22])), 0.1) << "fig4 starts in deep contact: " << rows[1];
    }
  }
  // fig4 starts in deep contact: its first step has colliding points (column n_colliding).
  const auto rows = lines(slurp(testing::TempDir() + "/cli/fig4_two_tumours.json/forces.csv"));
  ASSERT_GT(rows.size(), 2u);
  std::stringstream ss(rows[1]);
  std::string cell;
  for (int k = 0; k < 6; ++k) std::getline(ss, cell, ',');
  EXPECT_GT(std::stoi(cell), 0) << rows[1];
}

TEST(Cli, SameSceneSameStateHash) {
  const std::string a = tmp("det_a"), b = tmp("det_b");
  ASSERT_EQ(cli("run " + kScenes + "fig5_force_continuity.json --frames 4 --no-images -q --out " + a, a).code, 0);
  ASSERT_EQ(cli("run " + kScenes + "fig5_force_continuity.json --frames 4 --no-images -q --out " + b, b).code, 0);
  EXPECT_EQ(json::parse(slurp(a + "/run.json"))["state_hash"], json::parse(slurp(b + "/run.json"))["state_hash"]);
}

#ifdef SOFTCONTACT_HAVE_RENDER
TEST(Cli, RunWritesFramesAndCompareWritesTheContinuityFigure) {
  const std::string out = tmp("frames");
  CliResult r =
      cli("run " + kScenes + "fig5_force_continuity.json --frames 2 --width 320 --height 180 -q --out " + out, out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out + "/frame_00000.png"));
  EXPECT_TRUE(fs::exists(out + "/frame_00001.png"));
  EXPECT_FALSE(fs::exists(out + "/frame_00002.png"));
  const std::string cmp = tmp("compare");
  r = cli(
      "compare " + kScenes +
          "fig5_force_continuity.json --methods paper,linear,exponential --frames 3 --width 480 --height 180 -q --out " +
          cmp,
      cmp);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"forces_paper.csv", "forces_linear.csv", "forces_exponential.csv", "force_continuity.png",
                        "force_continuity.csv", "frame_00002.png", "run.json"})
    EXPECT_TRUE(fs::exists(cmp + "/" + f)) << f;
  const auto rows = lines(slurp(cmp + "/force_continuity.csv"));
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].rfind("method,max_jump_N,rms_jump_N", 0), 0u);
  const json j = json::parse(slurp(cmp + "/run.json"));
  EXPECT_EQ(j["methods"].size(), 3u);
}

TEST(Cli, DiffExitCodes) {
  const std::string out = tmp("diff");
  ASSERT_EQ(
      cli("run " + kScenes + "fig5_force_continuity.json --frames 2 --width 160 --height 120 -q --out " + out, out)
          .code,
      0);
  const std::string f0 = out + "/frame_00000.png", f1 = out + "/frame_00001.png";
  EXPECT_EQ(cli("diff " + f0 + " " + f0, out + "/d0").code, 0);
  const CliResult d = cli("diff " + f0 + " " + out + "/run.json", out + "/d2");
  EXPECT_EQ(d.code, 2);
  EXPECT_EQ(lines(d.err).size(), 1u) << d.err;
  EXPECT_EQ(cli("diff " + f0 + " " + out + "/nope.png", out + "/d3").code, 2);
}
#endif

// diff of CSVs and run.jsons as users have them: CRLF line ends (a spreadsheet's save) are the same
// table; a renamed or extra column is named; quoted fields are fields; a run.json against a file
// that is not one is bad input (exit 2, one line), not a difference.
TEST(Cli, DiffNamesTheColumnAndTakesCrlfAndQuotes) {
  const std::string out = tmp("diff_csv");
  fs::create_directories(out);
  auto put = [&](const std::string& name, const std::string& text) {
    std::ofstream(out + "/" + name, std::ios::binary) << text;
    return out + "/" + name;
  };
  const std::string lf = put("lf.csv", "t,fx,fz\n0.001,1.5,2\n0.002,1.25,3\n");
  const std::string crlf = put("crlf.csv", "t,fx,fz\r\n0.001,1.5,2\r\n0.002,1.25,3\r\n");
  const std::string quoted = put("quoted.csv", "\"t\",\"fx\",fz\n0.001,\"1.5\",2\n0.002,1.25,\"3\"");
  const std::string renamed = put("renamed.csv", "t,f_x,fz\n0.001,1.5,2\n0.002,1.25,3\n");
  const std::string extra = put("extra.csv", "t,fx,fz,late_ms\n0.001,1.5,2,0\n0.002,1.25,3,0\n");
  const std::string open_quote = put("open.csv", "t,fx,fz\n0.001,\"1.5,2\n");
  EXPECT_EQ(cli("diff " + lf + " " + crlf, out + "/a").code, 0) << cli("diff " + lf + " " + crlf, out + "/a").out;
  EXPECT_EQ(cli("diff " + lf + " " + quoted, out + "/b").code, 0);
  CliResult r = cli("diff " + lf + " " + renamed, out + "/c");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("columns differ at column 2: 'fx' in " + lf + ", 'f_x' in " + renamed), std::string::npos)
      << r.out;
  r = cli("diff " + lf + " " + extra, out + "/d");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("column 4 'late_ms' only in " + extra), std::string::npos) << r.out;
  r = cli("diff " + lf + " " + open_quote, out + "/e");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("open.csv:2: expected a closing quote"), std::string::npos) << r.err;
  // run.json against [] (and against an object that is not a run's).
  const std::string run = out + "/run";
  ASSERT_EQ(cli("run " + kScenes + "fig4_two_tumours.json --no-images -q --frames 1 --out " + run, run + "_r").code, 0);
  for (const auto& [name, text] : std::vector<std::pair<std::string, std::string>>{{"list.json", "[]"},
                                                                                   {"other.json", "{\"a\": 1}"}}) {
    const std::string f = put(name, text);
    r = cli("diff " + run + "/run.json " + f, out + "/f");
    EXPECT_EQ(r.code, 2) << name << ": " << r.out << r.err;
    EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
    EXPECT_NE(r.err.find(name + ": expected a run's run.json"), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << "the run.json was echoed: " << r.out.substr(0, 200);
  }
}

TEST(Cli, BadInputIsOneLineAndExitCode2) {
  const std::string out = tmp("bad");
  fs::create_directories(out);
  struct C {
    std::string args, expect;
  };
  const std::vector<C> cases = {
      {"run " + out + "/missing.json --out " + out, "missing.json"},
      {"run " + kScenes + "fig4_two_tumours.json --set /bodies/0/material/young_modulus=-1 --out " + out,
       "/bodies/0/material/young_modulus: expected a number in (0"},
      {"run " + kScenes + "fig4_two_tumours.json --set nonsense --out " + out, "expected POINTER=VALUE"},
      {"mesh --shape sphere --from x.stl --out " + out + "/o", "--shape excludes --from"},
      {"study " + kScenes + "fig4_two_tumours.json --knobs dt --values mu=0.5 --out " + out + "/o",
       "--values mu: expected a knob of --knobs"},
      {"run " + kScenes + "fig4_two_tumours.json --set /a~2b=1 --out " + out,
       "--set /a~2b=1: expected a JSON pointer such as /bodies/0/material/young_modulus ('/' before each key; in a "
       "key, '~' written ~0 and '/' written ~1)"},
      {"compare " + kScenes + "fig4_two_tumours.json --methods paper,bogus --out " + out, "bogus"},
      {"run " + kScenes + "fig4_two_tumours.json --frames 0 --out " + out, "--frames"},
      {"frobnicate", "subcommand"},
      {"info " + out + "/missing.msh", "missing.msh"},
      {"run " + out + " --out " + out + "/o", "expected a file, found a directory"},
      {"info " + out + "/dir.msh", "dir.msh: expected a file, found a directory"},
      {"run " + out + "/trunc.json --out " + out + "/o", "trunc.json:1:"},
      {"run " + out + "/garbage.json --out " + out + "/o", "garbage.json:1: expected a text file"},
      {"run " + out + "/empty.json --out " + out + "/o", "empty.json:1:1: expected valid JSON"},
      {"run " + out + "/deep.json --out " + out + "/o", "deep.json:1:65: expected at most 64 levels of nesting"},
      {"run " + out + "/overflow.json --out " + out + "/o",
       "overflow.json:2:22: expected a number within double range, found 1e999"},
      {"run " + out + "/huge.json --out " + out + "/o", "huge.json: expected a file of at most"},
      // A surface meshed far finer than anyone means: refused before TetGen starts (it grew to 10 GB).
      {"mesh --from " + kScenes + "meshes/lump_mm.stl --units mm --max-edge 0.00005 --out " + out + "/o",
       "lump_mm.stl: max_edge 5e-05 m would make about 1.01e+09 tets (4.98e-06 m³ enclosed), over the limit of "
       "500000; a larger max_edge, or raise the limit with --max-tets"},
      {"run " + kScenes + "own_mesh.json --set /bodies/0/mesh/max_edge=3e-5 --out " + out + "/o",
       "raise the limit with /bodies/0/mesh/max_tets"},
      // claims with nothing that may collide: said up front (it aborted once, a thread left unjoined).
      {"claims " + kScenes + "fig5_force_continuity.json --duration 0.05 --no-images -q --set /simulation/pairs=[] "
       "--out " + out + "/o",
       "/simulation/pairs: expected a probe pair or a body–body pair"},
      // claims over a window in which nothing touches: refused, not "smooth, no penetration".
      {"claims " + kScenes + "fig5_force_continuity.json --duration 0.1 --no-images -q --out " + out + "/o",
       "nothing collides in the 0.1 s claims measures; claims needs contact"},
      // A body name heads CSV columns: a comma or a newline in it is refused, not quoted.
      {"run " + kScenes + "fig4_two_tumours.json --set '/bodies/0/name=\"t,x\"' --out " + out + "/o",
       "/bodies/0/name: expected a name of at most 64 letters, digits, '_', '-', '.' or spaces"},
      {"run " + kScenes + "fig4_two_tumours.json --set '/bodies/0/name=\"t\\nx\"' --out " + out + "/o",
       "found \"t\\nx\""},
      {"run " + kScenes + "fig4_two_tumours.json --set /bodies/0/material/density=0 --out " + out + "/o",
       "/bodies/0/material/density: expected a number in (0"},
      {"run " + kScenes + "fig4_two_tumours.json --set /simulation/dt=NaN --out " + out + "/o",
       "/simulation/dt: expected a number"},
      // Special files are refused before anything reads them (a FIFO would block forever).
      {"run " + out + "/fifo.json --out " + out + "/o",
       "fifo.json: expected a regular file, found a named pipe (FIFO)"},
      {"info " + out + "/fifo.msh", "fifo.msh: expected a regular file, found a named pipe (FIFO)"},
      {"run /dev/null --out " + out + "/o", "/dev/null: expected a regular file, found a device"},
      // The scene must be an object: the error names the scene, not an option the user never gave.
      {"run " + out + "/null.json --out " + out + "/o --frames 3",
       "null.json: expected the scene to be a JSON object, found null"},
      {"run " + out + "/array.json --out " + out + "/o",
       "array.json: expected the scene to be a JSON object, found an array"},
      // A run.json to re-make whose record is damaged.
      {"run " + out + "/badrun.json --out " + out + "/o", "badrun.json: /meshes/0: expected an object with a \"hash\""},
      // A key given twice is refused, not resolved silently in favour of the last.
      {"run " + out + "/dup.json --out " + out + "/o", "dup.json: /bodies/1/mesh/h: duplicate key"},
      {"run " + kScenes + "fig6_kidney_probe.json --set /probe/path/keys/0/p=[1e30,0,0] --out " + out + "/o",
       "/probe/path/keys/0/p: expected coordinates of magnitude <= 1e9 m"},
      {"run " + out + "/boxnomax.json --out " + out + "/o", "/bodies/0/fixed/0/max: expected the box's corner"},
      // Drawing keys and the contact sheet.
      {"run " + kScenes + "fig4_two_tumours.json --set /bodies/0/color=[2,0,0] --out " + out + "/o",
       "/bodies/0/color: expected RGB components between 0 and 1"},
      {"run " + kScenes + "fig4_two_tumours.json --set /bodies/1/opacity=0 --out " + out + "/o",
       "/bodies/1/opacity: expected a number in [0.05, 1]"},
      {"run " + kScenes + "fig4_two_tumours.json --set /render/view_dir=[0,0,2] --out " + out + "/o",
       "/render/view_dir: expected a direction that is not vertical"},
      {"compare " + kScenes + "fig4_two_tumours.json --sheet " + out + "/s.jpg --out " + out + "/o",
       "--sheet " + out + "/s.jpg: expected a file name ending in .png"},
      {"compare " + kScenes + "fig4_two_tumours.json --sheet " + out + "/nodir/s.png --out " + out + "/o",
       "expected an existing folder for it"},
      {"run " + kScenes + "fig4_two_tumours.json --sheet-frames 1 --out " + out + "/o",
       "--sheet-frames: expected --sheet FILE.png as well"},
      {"run " + kScenes + "fig4_two_tumours.json --frames 3 --sheet " + out + "/s.png --sheet-frames 0,3 --out " + out +
           "/o",
       "--sheet-frames: expected frame indices from 0 to 2, found 3"},
  };
  ASSERT_EQ(::mkfifo((out + "/fifo.json").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo((out + "/fifo.msh").c_str(), 0600), 0);
  testutil_write(out + "/null.json", "null\n");
  testutil_write(out + "/badrun.json",
                 R"({"format": "softcontact-run", "meshes": [1], "scene_document": {"bodies": []}})");
  testutil_write(out + "/dup.json",
                 R"({"bodies": [{"name": "a"}, {"name": "b", "mesh": {"shape": "sphere", "h": 0.004, "h": 0.003}}]})");
  testutil_write(out + "/array.json", "[1, 2]\n");
  testutil_write(out + "/boxnomax.json",
                 R"({"bodies": [{"name": "a", "fixed": [{"region": "box", "min": [-1, -1, -1]}]}]})");
  fs::create_directories(out + "/dir.msh");
  testutil_write(out + "/trunc.json", "{\"bodies\": [{\"name\": \"a\", \"mesh\": {\"sha");
  testutil_write(out + "/garbage.json", std::string("\x7f\x45\x4c\x46\x02\x01\x01\x00\x00\xff\xfe", 11));
  testutil_write(out + "/empty.json", "");
  testutil_write(out + "/deep.json", std::string(100000, '[') + std::string(100000, ']'));
  testutil_write(out + "/overflow.json", "{\"bodies\": [\n  {\"name\": \"a\", \"x\": 1e999}]}");
  testutil_write(out + "/huge.json", "{}");
  fs::resize_file(out + "/huge.json", (size_t(64) << 20) + 1);
  for (const auto& c : cases) {
    const CliResult r = cli(c.args, out + "/bad");
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_EQ(lines(r.err).size(), 1u) << c.args << "\n" << r.err;
  }
  // Bad input leaves no output folder behind (validation runs before anything is written).
  EXPECT_FALSE(fs::exists(out + "/o"));
}

// Every numeric flag of every command refuses NaN, infinities and out-of-range values in one
// short line that says what it expects (CLI11's own checks let NaN through a range and print an
// open bound as 309 digits).
TEST(Cli, EveryNumericFlagRefusesNaNAndInfinityInWords) {
  const std::string out = tmp("numeric"), f4 = kScenes + "fig4_two_tumours.json", png = out + "/a.png";
  fs::create_directories(out);
  const std::vector<std::pair<std::string, std::string>> flags = {
      {"run " + f4 + " --out " + out + "/o", "--frames"},
      {"run " + f4 + " --out " + out + "/o", "--width"},
      {"run " + f4 + " --out " + out + "/o", "--height"},
      {"run " + f4 + " --out " + out + "/o", "--threads"},
      {"run " + kScenes + "fig5_force_continuity.json --out " + out + "/o", "--haptic-rate"},
      {"compare " + f4 + " --out " + out + "/o", "--frames"},
      {"mesh --shape sphere", "--h"},
      {"mesh --from x.stl --out " + out + "/m", "--max-edge"},
      {"mesh --from x.stl --out " + out + "/m", "--quality"},
      {"diff " + png + " " + png, "--threshold"},
      {"diff " + png + " " + png, "--max-pixels"},
      {"diff " + png + " " + png, "--max-fraction"},
      {"diff " + png + " " + png, "--rtol"},
      {"diff " + png + " " + png, "--atol"},
      {"study --plan " + out + "/p", "--job"},
      {"study " + f4, "--duration"},
      {"study " + f4, "--threads"},
      {"hertz --out " + out + "/h", "--h"},
      {"claims " + f4 + " --out " + out + "/c", "--duration"},
      {"demo --out " + out + "/d", "--frames"},
  };
  for (const auto& [cmd, flag] : flags)
    for (const std::string v : {"nan", "inf", "-inf", "0", "1e999"}) {
      if (v == "0" && (flag == "--max-pixels" || flag == "--max-edge" || flag == "--threshold" ||
                       flag == "--max-fraction" || flag == "--rtol" || flag == "--atol"))
        continue;  // 0 is a valid value of these
      const CliResult r = cli(cmd + " " + flag + " " + v, out + "/r");
      const std::string what = cmd + " " + flag + " " + v + "\n" + r.err;
      EXPECT_EQ(r.code, 2) << what;
      EXPECT_NE(r.err.find(flag + ": expected "), std::string::npos) << what;
      EXPECT_EQ(lines(r.err).size(), 1u) << what;
      EXPECT_LT(r.err.size(), 200u) << what;
    }
  EXPECT_FALSE(fs::exists(out + "/o"));
}

TEST(Cli, InfoDescribesScenes) {
  const std::string out = tmp("info");
  fs::create_directories(out);
  const CliResult r = cli("info " + kScenes + "fig6_kidney_probe.json", out + "/info");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["bodies"].size(), 3u);
  EXPECT_EQ(j["pairs"].size(), 3u);
  EXPECT_EQ(j["bodies"][1]["attached_to"], "kidney");
  EXPECT_EQ(j["bodies"][1]["attach_two_way"], false);
  EXPECT_TRUE(j["effects"].contains("gravity"));
}

// `mesh --shape` stuffs curved shapes by default and takes --mesher; the statistics say which.
TEST(Cli, MeshShapeStuffsByDefaultAndTakesTheLattice) {
  const std::string out = tmp("mesh_shape");
  fs::create_directories(out);
  const CliResult s = cli("mesh --shape kidney --h 0.005", out + "/s");
  const CliResult l = cli("mesh --shape kidney --h 0.005 --mesher lattice", out + "/l");
  ASSERT_EQ(s.code, 0) << s.err;
  ASSERT_EQ(l.code, 0) << l.err;
  const json js = json::parse(s.out), jl = json::parse(l.out);
  EXPECT_EQ(js["mesher"], "stuffing");
  EXPECT_EQ(jl["mesher"], "lattice");
  EXPECT_EQ(jl["tets"], 9625);
  EXPECT_GT(js["min_dihedral_deg"].get<double>(), 12.0);
  EXPECT_EQ(json::parse(cli("mesh --shape box --h 0.005", out + "/b").out)["mesher"], "lattice");
  EXPECT_EQ(cli("mesh --shape kidney --mesher marching", out + "/bad").code, 2);
}

class CliSignal : public testing::TestWithParam<int> {};

// Ctrl-C (SIGINT) and SIGTERM (a job scheduler, `kill`) each end the run after the current frame.
TEST_P(CliSignal, StopsCleanlyAndSaysSo) {
  const int sig = GetParam();
  const std::string out = tmp("signal" + std::to_string(sig));
  fs::create_directories(out);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string scene = kScenes + "fig6_kidney_probe.json";
    freopen("/dev/null", "w", stderr);
    execl(SOFTCONTACT_CLI, SOFTCONTACT_CLI, "run", scene.c_str(), "--no-images", "--out", out.c_str(), (char*)nullptr);
    _exit(127);
  }
  // Wait until the run is under way: resume.json is written once the scene has loaded, after the
  // handler is installed (a fixed sleep is too short on a loaded machine under ASan).
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(out + "/resume.json") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  kill(pid, sig);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st)) << "killed by the signal instead of stopping cleanly";
  EXPECT_EQ(WEXITSTATUS(st), 1);
  const json j = json::parse(slurp(out + "/run.json"));
  EXPECT_EQ(j["interrupted"], true);
  EXPECT_LT(j["steps"].get<int>(), j["steps_planned"].get<int>());
  EXPECT_EQ(lines(slurp(out + "/forces.csv")).size(), size_t(j["steps"].get<int>() + 1));
}
INSTANTIATE_TEST_SUITE_P(Signals, CliSignal, testing::Values(SIGINT, SIGTERM));

namespace {
bool complete_png(const std::string& path) {
  const std::string b = slurp(path);
  return b.size() > 20 && b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0 && b.compare(b.size() - 8, 4, "IEND") == 0;
}
}  // namespace

TEST(Cli, KilledRunLeavesOnlyCompleteFilesAndResumesToTheSameImages) {
  const std::string ref = tmp("resume_ref"), out = tmp("resume");
  const std::string scene = kScenes + "fig4_two_tumours.json";
  const std::string opts = " --frames 60 --width 160 --height 90 -q";
  ASSERT_EQ(cli("run " + scene + " --out " + ref + opts, ref).code, 0);
  fs::create_directories(out);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    freopen("/dev/null", "w", stderr);
    execl(SOFTCONTACT_CLI, SOFTCONTACT_CLI, "run", scene.c_str(), "--out", out.c_str(), "--frames", "60", "--width",
          "160", "--height", "90", "-q", (char*)nullptr);
    _exit(127);
  }
  // SIGKILL (no chance to clean up) once a few frames are out.
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(out + "/frame_00004.png") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  kill(pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFSIGNALED(st)) << "the run ended before it could be killed; make it longer";
  int frames = 0;
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string n = e.path().filename().string();
    if (n == "resume.json") continue;
    ASSERT_EQ(n.rfind("frame_", 0), 0u) << "unexpected file after SIGKILL: " << n;
    EXPECT_TRUE(complete_png(e.path().string())) << n;
    ++frames;
  }
  EXPECT_GE(frames, 5);
  EXPECT_LT(frames, 60);
  // --resume with another command line is refused, touching nothing.
  const CliResult bad =
      cli("run " + scene + " --out " + out + opts + " --resume --set /simulation/dt=0.002", out + "_bad");
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_NE(bad.err.find("resume.json"), std::string::npos) << bad.err;
  EXPECT_EQ(lines(bad.err).size(), 1u) << bad.err;
  // The same command line with --resume finishes the run: the same images and forces, bit for bit.
  const CliResult r = cli("run " + scene + " --out " + out + opts + " --resume", out + "_resume");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(slurp(out + "/run.json"));
  EXPECT_EQ(j["resumed_from_frame"].get<int>(), frames);
  EXPECT_EQ(j["state_hash"], json::parse(slurp(ref + "/run.json"))["state_hash"]);
  EXPECT_EQ(slurp(out + "/forces.csv"), slurp(ref + "/forces.csv"));
  for (int f = 0; f < 60; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%05d.png", f);
    ASSERT_TRUE(fs::exists(out + name)) << name;
    EXPECT_EQ(slurp(out + name), slurp(ref + name)) << name;
  }
}

TEST(Cli, FullDiskOrUnwritableFolderIsAClearErrorAndExitCode1) {
  const std::string out = tmp("fulldisk");
  fs::create_directories(out);
  // A 60 KiB file-size limit (SIGXFSZ ignored) makes writes fail with EFBIG like a full disk: the
  // frames (~80 KiB) fail, forces.csv (~44 KiB) and run.json fit.
  const std::string cmd = "bash -c \"trap '' XFSZ; ulimit -f 60; exec '" SOFTCONTACT_CLI "' run '" + kScenes +
                          "fig4_two_tumours.json' --out '" + out +
                          "/run' --frames 10 --width 640 --height 360 -q\" 2>'" + out + "/err' </dev/null";
  const int st = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 1);
  const std::string err = slurp(out + "/err");
  EXPECT_NE(err.find("File too large"), std::string::npos) << err;
  EXPECT_EQ(lines(err).size(), 1u) << err;
  int on_disk = 0;
  for (const auto& e : fs::directory_iterator(out + "/run")) {  // no partial frame, no temp file
    const std::string n = e.path().filename().string();
    EXPECT_EQ(n.find(".tmp"), std::string::npos) << n;
    if (n.rfind("frame_", 0) == 0) {
      EXPECT_TRUE(complete_png(e.path().string())) << n;
      ++on_disk;
    }
  }
  // run.json (small enough to fit) counts the frames that reached the disk, not those drawn.
  EXPECT_EQ(json::parse(slurp(out + "/run/run.json"))["frames_written"].get<int>(), on_disk);
  // An output folder that cannot be created (a path under a regular file).
  testutil_write(out + "/file", "x");
  const CliResult r =
      cli("run " + kScenes + "fig4_two_tumours.json --out " + out + "/file/sub --frames 2 -q", out + "/unw");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot create the output folder"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
}

TEST(Cli, StudySweepsKnobsAgainstAFinestReference) {
  // A coarse Hertz block for 0.3 s (the probe touches at ~0.12 s): two knobs, small values.
  const std::string out = tmp("study");
  CliResult r = cli("study " + kScenes +
                        "hertz_indentation.json --set /bodies/0/mesh/h=0.006 --duration 0.3 "
                        "--knobs dt,attenuation --values dt=2,1.0 --values attenuation=0.25,1 -q --out " +
                        out,
                    out);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = lines(slurp(out + "/study.csv"));
  // reference + dt {2, 1.0 (the scene's 1, spelt otherwise: one row)} + lambda {0.25, 1, 0.5 (the
  // scene's, appended)}.
  ASSERT_EQ(rows.size(), 1u + 1 + 2 + 3);
  const auto head = split_csv(rows[0]);
  auto col = [&](const std::string& n) {
    return static_cast<size_t>(std::find(head.begin(), head.end(), n) - head.begin());
  };
  for (const char* c : {"knob", "value", "ms_step", "ms_contact", "force_error", "displacement_error", "max_depth_m",
                        "force_jump", "pareto", "tets", "dt", "ms_integrate", "ms_rotate", "ms_assemble", "ms_solve"})
    ASSERT_LT(col(c), head.size()) << c;
  const auto ref = split_csv(rows[1]);
  EXPECT_EQ(ref[col("knob")], "reference");
  EXPECT_EQ(std::stod(ref[col("force_error")]), 0.0);
  EXPECT_EQ(ref[col("pareto")], "0") << "the reference is what errors are measured against, not a candidate";
  // --values dt=2,1 sweeps less; the reference keeps the finest default time step (0.5 × dt).
  EXPECT_DOUBLE_EQ(std::stod(ref[col("dt")]), 0.0005);
  int pareto = 0;
  double base_err = -1;
  for (size_t i = 2; i < rows.size(); ++i) {
    const auto c = split_csv(rows[i]);
    const double fe = std::stod(c[col("force_error")]), de = std::stod(c[col("displacement_error")]);
    EXPECT_TRUE(std::isfinite(fe) && std::isfinite(de)) << rows[i];
    // The reference refines the mesh (resolution 0.75) and tightens CG: every row differs from it.
    EXPECT_GT(fe, 0.0) << rows[i];
    EXPECT_GT(de, 0.0) << rows[i];
    EXPECT_GT(std::stod(c[col("ms_step")]), 0.0);
    // The integration's phases are measured (medians over the steps, per phase).
    const double phases =
        std::stod(c[col("ms_rotate")]) + std::stod(c[col("ms_assemble")]) + std::stod(c[col("ms_solve")]);
    EXPECT_GT(phases, 0.0) << rows[i];
    EXPECT_GT(std::stoi(c[col("tets")]), 0);
    // Each row's steps against its own Δt: ordered figures, and "keeps real time" as defined.
    const double p99 = std::stod(c[col("ms_step_p99")]), p999 = std::stod(c[col("ms_step_p999")]),
                 mx = std::stod(c[col("ms_step_max")]), dt_ms = 1e3 * std::stod(c[col("dt")]);
    EXPECT_TRUE(0 < p99 && p99 <= p999 && p999 <= mx) << rows[i];
    EXPECT_EQ(c[col("keeps_realtime")] == "1", p999 <= dt_ms && mx <= 2 * dt_ms) << rows[i];
    EXPECT_EQ(std::stoi(c[col("steps_over_deadline")]) == 0, mx <= dt_ms) << rows[i];
    pareto += c[col("pareto")] == "1";
    if (c[col("baseline")] == "1") {
      if (base_err >= 0) { EXPECT_EQ(fe, base_err) << "the scene's own configuration recurs in every series"; }
      base_err = fe;
    }
  }
  EXPECT_GT(pareto, 0);
  EXPECT_LT(std::stoi(ref[col("tets")]), 10 * std::stoi(split_csv(rows[2])[col("tets")]));
  EXPECT_GT(std::stoi(ref[col("tets")]), std::stoi(split_csv(rows[2])[col("tets")]));  // finer mesh
  const std::string md = slurp(out + "/study.md");
  EXPECT_NE(md.find("| knob | value |"), std::string::npos);
  // It opens with the answer in words, and marks the reference.
  EXPECT_NE(md.find("\n**The answer.** "), std::string::npos) << md;
  EXPECT_NE(md.find("within 5 % of the reference"), std::string::npos) << md;
  EXPECT_NE(md.find("\n**Real time on this machine** (no step over its Δt at p99.9, none over 2Δt): "), std::string::npos)
      << md;
  EXPECT_NE(md.find("| p99 / max step (ms) | real time |"), std::string::npos) << md;
  EXPECT_NE(md.find("| **reference** | finest of every knob |"), std::string::npos) << md;
  EXPECT_NE(md.find("| rotate / assemble / solve (ms) | CG its |"), std::string::npos);
  EXPECT_NE(md.find("◆"), std::string::npos);
  // The noise line: the scene's settings re-run last, both costs positive.
  const size_t again = md.find("run again after every row: ");
  ASSERT_NE(again, std::string::npos);
  EXPECT_GT(std::stod(md.substr(again + 27)), 0.0);
  // Two knobs swept of many: the error floor of the unswept ones is said (resolution among them),
  // and each cost ratio the answer states inside the run's noise is marked so.
  const size_t floor_at = md.find("**Error floor:** the reference takes every knob at its finest, and this study does not sweep `resolution`");
  EXPECT_NE(floor_at, std::string::npos) << md.substr(0, 2000);
  EXPECT_EQ(md.find("`dt`", floor_at) > md.find(": where their finest", floor_at), true) << "dt was swept";
  {
    const double first = std::stod(md.substr(md.find(" against ", again) + 9));
    const double noise = std::abs(std::stod(md.substr(again + 27)) / first - 1);
    const std::string answer = md.substr(md.find("**The answer.** "), md.find("\n", md.find("**The answer.** ")) - md.find("**The answer.** "));
    const std::string mul = "×";
    for (size_t times = answer.find(mul); times != std::string::npos; times = answer.find(mul, times + 1)) {
      size_t used = 0;
      const double ratio = std::stod(answer.substr(times + mul.size()), &used);
      const size_t x = times + mul.size() + used;  // just after the number: " the time", then the mark or not
      ASSERT_EQ(answer.compare(x, 9, " the time"), 0) << answer;
      const bool marked = answer.compare(x, 21, " the time (inside thi") == 0;
      if (std::abs(std::abs(ratio - 1) - noise) > 0.01)  // both printed rounded: no verdict at the edge
        EXPECT_EQ(marked, std::abs(ratio - 1) <= noise) << "ratio " << ratio << ", noise " << noise << ": " << answer;
    }
  }
#ifdef SOFTCONTACT_HAVE_RENDER
  EXPECT_GT(fs::file_size(out + "/accuracy_vs_time.png"), 1000u);
#endif
  // Bad options: one line, exit code 2, nothing run.
  // --error displacement: the same rows, the front by displacement error.
  const std::string out2 = tmp("study_disp");
  r = cli(
      "study " + kScenes +
          "hertz_indentation.json --set /bodies/0/mesh/h=0.006 --duration 0.3 "
          "--knobs attenuation,stiffness_share --values attenuation=0.25,1 --values stiffness_share=0.5 --error displacement --no-images -q --out " +
          out2,
      out2);
  ASSERT_EQ(r.code, 0) << r.err;
  // lambda {0.25, 1, 0.5} + theta {0.5, 1 (the scene's, appended)} after the reference.
  EXPECT_EQ(lines(slurp(out2 + "/study.csv")).size(), 1u + 1 + 3 + 2);
  EXPECT_NE(slurp(out2 + "/study.csv").find("stiffness_share,0.5"), std::string::npos);
  EXPECT_NE(slurp(out2 + "/study.md").find("displacement error; `--error` chooses"), std::string::npos);
  for (const char* bad :
       {"--knobs resolution,colour", "--values dt=fast", "--values nothing=1", "--values dt", "--error speed",
        "--values attenuation=abc", "--values mu=0.5x", "--values stiffness_share=1.5", "--values stiffness_reuse=-1",
        "--values preconditioner=cholesky"}) {
    const std::string o = tmp("study_bad");
    r = cli("study " + kScenes + "hertz_indentation.json " + bad + " -q --out " + o, o);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.err;
    EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
    EXPECT_FALSE(fs::exists(o + "/study.csv")) << bad;
  }
}

TEST(Cli, HertzWritesTheComparisonPerMeshSpacing) {
  const std::string out = tmp("hertz");
  CliResult r =
      cli("hertz --h 0.006,0.005 --set /simulation/duration=0.4 --set '/probe/path/keys/1/t=0.3' "
          "--set '/probe/path/keys/2/t=0.4' -q --out " +
              out,
          out);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = lines(slurp(out + "/hertz.csv"));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].rfind("h,tets,vertices", 0), 0u);
  const auto curves = lines(slurp(out + "/hertz_curves.csv"));
  EXPECT_EQ(curves.size(), 1u + 2 * 400);
  EXPECT_NE(slurp(out + "/hertz.md").find("F_Hertz"), std::string::npos);
#ifdef SOFTCONTACT_HAVE_RENDER
  EXPECT_GT(fs::file_size(out + "/hertz.png"), 1000u);
#endif
}

TEST(Cli, HapticRateWritesTheFeedbackForceAtThatRate) {
  // Deformation at 4 ms, feedback force at 1 kHz.
  const std::string out = tmp("haptic");
  CliResult r = cli("run " + kScenes +
                        "fig5_force_continuity.json --set /simulation/dt=0.004 --frames 30 "
                        "--haptic-rate 1000 --no-images -q --out " +
                        out,
                    out);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(slurp(out + "/run.json"));
  const int steps = j["steps"].get<int>();
  const auto ticks = lines(slurp(out + "/forces.csv"));
  const auto step_rows = lines(slurp(out + "/forces_steps.csv"));
  EXPECT_EQ(ticks[0], "t,fx,fy,fz,f_mag,n_probe_contacts,max_depth,deformation_t");
  EXPECT_EQ(static_cast<int>(ticks.size()) - 1, 4 * steps);
  EXPECT_EQ(static_cast<int>(step_rows.size()) - 1, steps);
  EXPECT_EQ(j["haptic"]["samples"].get<int>(), 4 * steps);
  EXPECT_EQ(j["haptic"]["rate_hz"].get<double>(), 1000.0);
  int touching = 0;
  double last_t = 0;
  for (size_t i = 1; i < ticks.size(); ++i) {
    const auto c = split_csv(ticks[i]);
    ASSERT_EQ(c.size(), 8u) << ticks[i];
    const double t = std::stod(c[0]), f = std::stod(c[4]), td = std::stod(c[7]);
    EXPECT_NEAR(t - last_t, 1e-3, 1e-6);
    EXPECT_LT(td, t + 1e-9);          // the deformation used is never from the future
    EXPECT_GT(td, t - 0.004 - 1e-9);  // and at most one deformation step old
    EXPECT_TRUE(std::isfinite(f));
    touching += std::stoi(c[5]) > 0;
    last_t = t;
  }
  EXPECT_GT(touching, 100);
  r = cli("run " + kScenes + "fig4_two_tumours.json --haptic-rate 1000 --no-images -q --out " + tmp("haptic_bad"),
          tmp("haptic_bad"));
  EXPECT_EQ(r.code, 2) << r.err;  // no probe
  EXPECT_FALSE(fs::exists(tmp("haptic_bad") + "/run.json"));
}

// claims: every method over its parameter on a short fig5, the baselines' measured stable k, the
// torque change only where stages 3–4 run and do not restore it, the force error against the
// fine reference, and the contact surface per step for each method at the scene's settings.
TEST(Cli, ClaimsSweepsEachMethodAndBoundsTheBaselinesStiffness) {
  const std::string out = tmp("claims");
  const CliResult r =
      cli("claims " + kScenes + "fig5_force_continuity.json --duration 0.4 --no-images --out " + out, out);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rows = lines(slurp(out + "/claims.csv"));
  // Progress (not -q): every sweep run once, counted [1/N] … [N/N] as they finish, each naming its run.
  {
    std::set<int> counts, runs;
    int total = 0;
    for (const auto& l : lines(r.err)) {
      int k = 0, n = 0, i = 0;
      if (std::sscanf(l.c_str(), "softcontact claims: [%d/%d] run %d:", &k, &n, &i) == 3)
        counts.insert(k), runs.insert(i), total = n;
    }
    EXPECT_GT(total, 20) << r.err;
    EXPECT_EQ(static_cast<int>(counts.size()), total) << r.err;
    EXPECT_EQ(static_cast<int>(runs.size()), total) << r.err;
    if (!counts.empty()) EXPECT_EQ(*counts.rbegin(), total);
  }
  // The header, 6 + 6 k, 4 n_s, 3 + 3 + 3 of the paper's parameters, 3 + 3 + 3 of the variants, 7
  // methods at the scene's settings.
  ASSERT_EQ(rows.size(), 42u);
  const auto head = split_csv(rows[0]);
  const auto col = [&](const std::string& n) { return std::find(head.begin(), head.end(), n) - head.begin(); };
  int paper = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    const auto v = split_csv(rows[i]);
    const double torque = std::stod(v[col("torque_error_max")]);
    ASSERT_EQ(v.size(), head.size()) << rows[i];
    const bool kept = rows[i].find("+moment") != std::string::npos;
    if (v[1] == "paper") {
      ++paper;
      if (kept) EXPECT_LT(torque, 1e-9) << rows[i];  // the correction restores the moment
      else EXPECT_GT(torque, 1e-3) << rows[i];       // redistribution moves the moment
    } else {
      EXPECT_EQ(torque, 0) << rows[i];  // no stage 3–4: nothing moves
    }
    if (v[col("diverged")] == "0") {
      EXPECT_GT(std::stod(v[col("residual_penetration_mm")]), 0) << rows[i];
      const double fe = std::stod(v[col("force_error")]);
      EXPECT_TRUE(fe > 0 && fe < 10) << rows[i];
      // Each run's steps against Δt, as run.json's step_ms: a distribution, its misses counted.
      const double p99 = std::stod(v[col("step_ms_p99")]), mx = std::stod(v[col("step_ms_max")]);
      const long over = std::stol(v[col("steps_over_deadline")]);
      EXPECT_TRUE(p99 > 0 && p99 <= mx) << rows[i];
      EXPECT_TRUE(over >= 0 && over <= 400) << rows[i];
      EXPECT_EQ(over > 0, mx > 1.0) << rows[i];  // Δt = 1 ms
    }
  }
  EXPECT_EQ(paper, 18);
  EXPECT_NE(slurp(out + "/claims.md").find("| steps over Δt |"), std::string::npos);
  // The contact surface over time: each of the 7 methods, one row per step of the 0.4 s run.
  const auto surf = lines(slurp(out + "/surface.csv"));
  ASSERT_EQ(surf.size(), 1u + 7u * 400u);
  std::map<std::string, double> area_max;
  for (size_t i = 1; i < surf.size(); ++i) {
    const auto v = split_csv(surf[i]);
    area_max[v[0]] = std::max(area_max[v[0]], std::stod(v[3]));
  }
  ASSERT_EQ(area_max.size(), 7u);
  for (const auto& [m, a] : area_max) EXPECT_GT(a, 1.0) << m;  // mm²: the probe touches in 0.4 s
  const auto lim = lines(slurp(out + "/stable_k.csv"));
  ASSERT_EQ(lim.size(), 3u);
  for (size_t i = 1; i < 3; ++i) {
    const auto v = split_csv(lim[i]);
    EXPECT_GT(std::stod(v[1]), 0) << lim[i];     // some swept k is stable …
    EXPECT_LT(std::stod(v[3]), 0.05) << lim[i];  // … and smooth there
  }
  const std::string md = slurp(out + "/claims.md");
  EXPECT_NE(md.find("stability estimate 4·m/Δt²"), std::string::npos);
}

// mesh --from: a surface file in millimetres tetrahedralized by TetGen; the volume fills the
// surface; .node/.ele and .msh 4.1 read back by info.
// A signal while TetGen meshes (a ~6 s mesh, interrupted after 1.5 s, in a session of its own as
// a batch job would be): TetGen is stopped, its temporary folder removed, and the command ends
// at once with exit 1 saying so; not exit 2 "tetgen failed" once TetGen is done, nor an orphan.
TEST(Cli, ASignalWhileTetGenMeshesStopsItAndTheCommand) {
  const std::string out = tmp("tetgen_signal");
  fs::create_directories(out + "/tmp");
  for (const char* sig : {"TERM", "INT"}) {
    fs::remove(out + "/rc"), fs::remove(out + "/ms");
    const std::string script = "cd '" + out + "' || exit 1; TMPDIR='" + out + "/tmp' setsid '" SOFTCONTACT_CLI "' mesh --from '" +
                               kScenes + "meshes/lump_mm.stl' --units mm --max-edge 0.0005 --max-tets 2000000 --out '" + out +
                               "/m' 2> err & pid=$!; sleep 1.5; t0=$(date +%s%N); kill -" + sig +
                               " $pid; wait $pid; echo $? > rc; echo $(( ($(date +%s%N) - t0) / 1000000 )) > ms";
    testutil_write(out + "/run.sh", script + "\n");
    ASSERT_EQ(std::system(("bash '" + out + "/run.sh'").c_str()), 0) << sig;
    EXPECT_EQ(std::stoi(slurp(out + "/rc")), 1) << sig << ": " << slurp(out + "/err");
    EXPECT_NE(slurp(out + "/err").find("interrupted"), std::string::npos) << slurp(out + "/err");
    EXPECT_EQ(lines(slurp(out + "/err")).size(), 1u) << slurp(out + "/err");
    EXPECT_LT(std::stoi(slurp(out + "/ms")), 2500) << sig << ": the command waited for TetGen";
    EXPECT_TRUE(fs::is_empty(out + "/tmp")) << sig << ": TetGen's temporary folder was left";
    EXPECT_FALSE(fs::exists(out + "/m.node")) << sig;
  }
}

TEST(Cli, MeshFromASurfaceFileWritesTetGenAndGmsh) {
  const std::string out = tmp("mesh_from");
  fs::create_directories(out);
  const CliResult r = cli(
      "mesh --from " + kScenes + "meshes/lump_mm.stl --units mm --max-edge 0.004 --msh --out " + out + "/lump", out);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_NEAR(j["volume_over_surface"].get<double>(), 1.0, 1e-9);
  EXPECT_GT(j["tets"].get<int>(), 1000);
  EXPECT_GT(j["min_dihedral_deg"].get<double>(), 1.0);
  // 15 × 10 × 8 mm radii: 4/3·π·abc = 5.03e-6 m³, the 1280-triangle surface a little under it.
  EXPECT_NEAR(j["surface"]["volume"].get<double>(), 4.0 / 3.0 * M_PI * 0.015 * 0.010 * 0.008, 0.02 * 5.03e-6);
  for (const char* ext : {".node", ".ele", ".msh"}) {
    const CliResult i = cli("info " + out + "/lump" + ext, out + "_info");
    ASSERT_EQ(i.code, 0) << ext << i.err;
    EXPECT_EQ(json::parse(i.out)["tets"], j["tets"]) << ext;
  }
  // info on the surface itself: what the check found, its volume in the file's units (mm³), and
  // its summary in the first lines (README: `info FILE | head -5`).
  const CliResult si = cli("info " + kScenes + "meshes/lump_mm.stl", out + "_surface_info");
  ASSERT_EQ(si.code, 0) << si.err;
  const json sj = json::parse(si.out);
  EXPECT_EQ(sj["triangles"], 1280);
  EXPECT_EQ(sj["shells"], 1);
  EXPECT_NEAR(sj["volume"].get<double>(), j["surface"]["volume"].get<double>() * 1e9, 1e-6 * 5e3);
  const auto first = lines(si.out);
  ASSERT_GE(first.size(), 5u);
  EXPECT_NE(first[2].find("\"triangles\""), std::string::npos) << si.out;
  EXPECT_NE(first[4].find("\"volume\""), std::string::npos) << si.out;
  // Without --out, as --shape: the same figures, no file written.
  const std::string dry = tmp("mesh_from_dry");
  fs::create_directories(dry);
  const CliResult d =
      cli_env("cd '" + dry + "' && ", "mesh --from " + kScenes + "meshes/lump_mm.stl --units mm --max-edge 0.004", dry + "_run");
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_EQ(json::parse(d.out)["tets"], j["tets"]);
  EXPECT_TRUE(json::parse(d.out)["written"].empty());
  EXPECT_TRUE(fs::is_empty(dry));
}

// Malformed surface files: one line naming the file (and line, byte or triangle), exit 2, and
// no output file.
TEST(Cli, MalformedSurfaceFilesExitTwoWithOneLine) {
  const std::string dir = tmp("bad_surfaces");
  fs::create_directories(dir);
  auto put = [&](const std::string& name, const std::string& bytes) {
    std::ofstream(dir + "/" + name, std::ios::binary) << bytes;
    return dir + "/" + name;
  };
  std::string stl(84, '\0');
  const std::vector<std::pair<std::string, std::string>> cases = {
      {put("open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\n"), "expected a closed surface"},
      {put("flipped_open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), "expected a closed surface"},
      {put("truncated.stl", stl.substr(0, 80) + std::string("\x02\0\0\0", 4) + std::string(60, '\0')),
       "byte 80: expected a binary STL"},
      {put("nan.stl", "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 NaN\n"),
       "nan.stl:4: expected a vertex coordinate"},
      {put("empty.stl", stl), "expected at least one triangle, found none"},
      {put("empty.ply",
           "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n"
           "element face 0\nproperty list uchar int vertex_indices\nend_header\n"),
       "expected at least one triangle"},
  };
  for (const auto& [file, expect] : cases) {
    const CliResult r = cli("mesh --from " + file + " --out " + dir + "/out", dir + "_r");
    EXPECT_EQ(r.code, 2) << file << ": " << r.err;
    EXPECT_NE(r.err.find(expect), std::string::npos) << file << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << file << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir + "/out.node")) << file;
  }
}

// scenes/own_mesh.json meshes its STL on load into the cache, runs with the probe (finite forces,
// contact), and a second load reads the cache instead of meshing again; a body metres across warns.
TEST(Cli, OwnMeshSceneMeshesOnceIntoTheCacheAndRuns) {
  const std::string out = tmp("own_mesh"), cache = tmp("own_mesh_cache");
  fs::remove_all(cache);
  const std::string env = "SOFTCONTACT_CACHE='" + cache + "' ";
  CliResult r = cli_env(env, "run " + kScenes + "own_mesh.json --no-images -q --out " + out, out);
  ASSERT_EQ(r.code, 0) << r.err;
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(cache)) entries.push_back(e.path());
  ASSERT_EQ(entries.size(), 3u);  // one .node, one .ele, their .stamp
  std::sort(entries.begin(), entries.end());
  const auto stamp = fs::last_write_time(entries[0]);
  const auto rows = lines(slurp(out + "/forces.csv"));
  ASSERT_GT(rows.size(), 900u);
  int contact = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    const auto v = split_csv(rows[i]);
    for (const auto& c : v) ASSERT_TRUE(std::isfinite(std::stod(c))) << rows[i];
    contact += std::stod(v[5]) > 0;
  }
  EXPECT_GT(contact, 300);  // the probe presses for most of the second
  r = cli_env(env, "info " + kScenes + "own_mesh.json", out + "_again");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(fs::last_write_time(entries[0]), stamp);  // read from the cache, not written again
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(cache)) ++n;
  EXPECT_EQ(n, 3u);
  // A valid mesh swapped into the entry is not used: the load meshes again and restores it.
  const std::string node = entries[1].string(), ele = entries[0].string();  // sorted: .ele, .node, .stamp
  ASSERT_EQ(fs::path(node).extension(), ".node");
  const std::string meshed = slurp(node);
  ASSERT_EQ(cli("mesh --shape sphere --h 0.006 --out " + out + "_other", out + "_other").code, 0);
  fs::copy_file(out + "_other.node", node, fs::copy_options::overwrite_existing);
  fs::copy_file(out + "_other.ele", ele, fs::copy_options::overwrite_existing);
  r = cli_env(env, "info " + kScenes + "own_mesh.json", out + "_swapped");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(slurp(node), meshed) << "the swapped mesh was used";
  // Read in metres, the millimetre file is a body 38 m across: the load warns.
  r = cli_env(env, "info " + kScenes + "own_mesh.json --set /bodies/0/mesh/units=\"m\" --set /bodies/0/mesh/max_edge=0",
              out + "_m");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("\"units\""), std::string::npos) << r.err;
}
