// softcontact CLI: a thin layer over sim/ and render/. Exit codes: 0 done, 1 run failed (or
// interrupted, or images differ for `diff`), 2 bad input or usage (one line on stderr).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli_checks.hpp"
#include "claims.hpp"
#include "app/scene_load.hpp"
#include "mesh_cmd.hpp"
#ifdef SOFTCONTACT_HAVE_TETGEN
#include "sim/copyleft/tetgen.hpp"
#endif
#include "diff.hpp"
#include "hertz.hpp"
#include "info_cmd.hpp"
#include "runner.hpp"
#include "sim/io/mesh_io.hpp"
#include "sim/io/process.hpp"
#include "sim/mesh/mesher.hpp"
#include "sim/io/scene.hpp"
#include "study.hpp"
#include "version.hpp"
#ifdef SOFTCONTACT_HAVE_RENDER
#include "render/video_encoder.hpp"
#endif

#ifndef SOFTCONTACT_SOURCE_DIR
#define SOFTCONTACT_SOURCE_DIR "."
#endif

namespace {
using nlohmann::json;

// argv as a shell would take it back: words quoted where they need it.
std::string command_line(int argc, char** argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    const bool plain = !a.empty() && a.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"
                                         "-_./=,:+@%") == std::string::npos;
    std::string q = "'";
    for (char c : a) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    line += (i ? " " : "") + (plain ? a : q + "'");
  }
  return line;
}

std::vector<sim::Method> parse_methods(const std::string& list) {
  std::vector<sim::Method> m;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) m.push_back(sim::parse_method(item));
  if (m.empty())
    throw sim::InputError("--methods: expected a comma-separated list of paper, linear, exponential, intersected");
  return m;
}

// The command line: every subcommand's options, bound to the members they fill, and the dispatch.
struct Cli {
  CLI::App app{"softcontact: collision response between deformable tissues (Wang et al.), rendered off-screen"};
  std::string file;
  std::vector<std::string> sets;
  std::string shape = "kidney", mesh_out, mesher;
  double h = 0.005;
  app::MeshFromOptions mfo;
  app::RunOptions ro;
  int frames = 0, width = 0, height = 0, threads = 0;
  bool no_hud = false, no_images = false;
  std::string methods = "paper,linear,exponential,intersected", method;
  app::DiffCliOptions dop;
  bool count_aa = false;
  app::StudyOptions so;
  std::string knobs_list;
  std::vector<std::string> value_lists;
  app::HertzOptions ho;
  app::ClaimsOptions co;
  std::string demo_out = "out/demo";
  CLI::App *info = nullptr, *mesh = nullptr, *run = nullptr, *compare = nullptr, *diff = nullptr, *study = nullptr,
           *hertz = nullptr, *claims = nullptr, *demo = nullptr;
  CLI::Option *mesh_from = nullptr, *study_out = nullptr, *study_error = nullptr;

  Cli() {
    app.require_subcommand(1);
    app.set_version_flag("--version", app::version_line());
    ho.scene = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/hertz_indentation.json";
    add_info_and_mesh();
    add_run_and_compare();
    add_diff();
    add_study();
    add_hertz_claims_demo();
  }

  void add_info_and_mesh() {
  info = app.add_subcommand("info", "Print a mesh file's or a scene's statistics as JSON");
  info->add_option("FILE", file, "mesh (.node/.ele, .msh, .vtk) or scene (.json)")->required();
  info->add_option("--set", sets, "override a scene value: /json/pointer=VALUE (repeatable)");

  mesh = app.add_subcommand(
      "mesh", "Mesh a procedural shape or tetrahedralize a surface file (--from), print its statistics, write it");
  auto* mesh_shape = mesh->add_option("--shape", shape, "sphere | ellipsoid | kidney | box")->capture_default_str();
  mesh_from = mesh->add_option("--from", mfo.from, "surface file: .stl (ASCII or binary), .obj, .ply");
  mesh_from->excludes(mesh_shape);
  mesh->add_option("--max-edge", mfo.mesh.max_edge,
                   "with --from: target longest edge (m, after --units); 0: TetGen's sizing")
      ->check(app::non_negative());
  mesh->add_option("--max-tets", mfo.mesh.max_tets,
                   "with --from: refuse, before meshing, a --max-edge expected to make more tets")
      ->capture_default_str()
      ->check(app::in_range(1, 2e8));
  mesh->add_option("--quality", mfo.mesh.quality, "with --from: radius-edge ratio bound (TetGen -q)")
      ->capture_default_str()
      ->check(app::in_range(1.1, 10.0));
  mesh->add_option("--units", mfo.units, "with --from: the file's length unit")
      ->capture_default_str()
      ->check(CLI::IsMember({"m", "cm", "mm"}));
  mesh->add_flag("--msh", mfo.msh, "with --from: also write BASE.msh (Gmsh 4.1)");
  mesh->add_option("--h", h, "lattice spacing (m)")->capture_default_str()->check(app::positive());
  mesh->add_option("--mesher", mesher, "lattice | stuffing (default: stuffing, a box: lattice)")
      ->check(CLI::IsMember({"lattice", "stuffing"}));
  mesh->add_option("--out", mesh_out, "write TetGen files BASE.node / BASE.ele (without it: the mesh's figures only)");

  }

  void add_run_and_compare() {
  auto add_run_opts = [&](CLI::App* c) {
    c->add_option("SCENE", file, "scene file (.json)")->required();
    c->add_option("--out", ro.out, "output folder")->capture_default_str();
    c->add_option("--frames", frames, "number of frames (overrides the scene's duration)")
        ->check(app::in_range(1, 10000000));
    c->add_option("--set", sets, "override a scene value: /json/pointer=VALUE (repeatable)");
    c->add_option("--backend", ro.backend, "off-screen GL: osmesa | egl")
        ->capture_default_str()
        ->check(CLI::IsMember({"osmesa", "egl"}));
    c->add_option("--width", width, "image width (px)")->check(app::in_range(16, 8192));
    c->add_option("--height", height, "image height (px)")->check(app::in_range(16, 8192));
    c->add_flag("--no-hud", no_hud, "no HUD overlay");
    c->add_option("--threads", threads,
                  "threads for the FEM solve (bitwise the same result for any count; default: the "
                  "scene's simulation.solver.threads, 1)")
        ->check(app::in_range(1, 64));
    c->add_flag("--no-images", no_images, "no PNG frames (with --video: the video only; else CSV/JSON only)");
    c->add_option("--video", ro.video, "also encode the frames with ffmpeg: FILE.mp4 | FILE.webm | FILE.gif");
    c->add_option("--vtk", ro.vtk, "also write the bodies and the probe as a ParaView series: DIR/series.pvd");
    c->add_option("--sheet", ro.sheet, "also a contact sheet FILE.png: chosen frames (rows) x methods, labelled");
    c->add_option("--sheet-frames", ro.sheet_frames, "the sheet's frames, 0-based, comma-separated (default: four)")
        ->delimiter(',');
    c->add_flag("-q,--quiet", ro.quiet, "no progress output");
    c->add_flag("--resume", ro.resume,
                "continue the interrupted run in --out from its last complete frame (same command line)");
  };
  run = app.add_subcommand("run", "Simulate a scene and render DIR/frame_NNNNN.png, forces.csv, run.json");
  add_run_opts(run);
  run->add_option("--method", method, "override the scene's response method");
  run->add_option("--haptic-rate", ro.haptic_rate,
                  "decoupled haptic loop: the probe's feedback force at this rate (Hz) in forces.csv, against the "
                  "latest deformation; the deformation keeps the scene's dt (per-step rows in forces_steps.csv)")
      ->check(app::in_range(1.0, 1e6));
  run->add_flag("--realtime", ro.realtime,
                "pace the run to the wall clock: each step starts when it is due (haptic ticks too); a late step is "
                "said at once, counted in run.json's step_ms, and the HUD shows the real-time factor");
  compare = app.add_subcommand("compare", "Simulate a scene with several methods, side by side");
  add_run_opts(compare);
  compare->add_option("--methods", methods, "comma-separated methods")->capture_default_str();

  }

  void add_diff() {
  diff = app.add_subcommand("diff",
                                  "Compare two PNGs, two run folders (every frame and forces.csv), two forces.csv or "
                                  "two run.json: exit 0 match, 1 differ, 2 bad input");
  diff->add_option("A", dop.a, "first PNG, run folder, forces.csv or run.json")->required();
  diff->add_option("B", dop.b, "second, of the same kind")->required();
  diff->add_option("--out", dop.out,
                   "the diff image (PNGs) or a folder of them (run folders): red differs, yellow "
                   "anti-aliasing forgiven");
  diff->add_option("--threshold", dop.threshold, "per-pixel YIQ colour distance allowed, 0-1 (pixelmatch's)")
      ->capture_default_str()
      ->check(app::in_range(0.0, 1.0));
  diff->add_flag("--count-antialiasing", count_aa, "count pixels on anti-aliased edges too");
  diff->add_option("--max-pixels", dop.max_pixels, "pixels allowed to differ (default 0: any pixel fails)")
      ->check(app::non_negative());
  diff->add_option("--max-fraction", dop.max_fraction, "fraction of pixels allowed to differ (default 0)")
      ->check(app::in_range(0.0, 1.0));
  diff->add_option("--rtol", dop.rtol, "numbers (forces.csv, run.json): relative tolerance")
      ->capture_default_str()
      ->check(app::non_negative());
  diff->add_option("--atol", dop.atol, "numbers: absolute tolerance, in the column's unit")
      ->capture_default_str()
      ->check(app::non_negative());

  }

  void add_study() {
  study = app.add_subcommand("study",
                                   "Sweep accuracy knobs one at a time against a finest-settings reference: "
                                   "DIR/study.csv, study.md, accuracy_vs_time.png");
  study->add_option("SCENE", so.scene, "scene file (.json); not with --job or --collect");
  study_out = study->add_option("--out", so.out, "output folder (with --collect: DIR)")->capture_default_str();
  study->add_option("--plan", so.plan,
                    "write the study's jobs into DIR (jobs.txt, one command line each; plan.json) instead of "
                    "running them; with --job: the plan to run a job of");
  study->add_option("--job", so.job, "run line K of the plan's jobs.txt into DIR/results/ (needs --plan DIR)")
      ->check(app::positive());
  study->add_option("--collect", so.collect, "write study.csv, study.md and the plot from the results in DIR");
  study->add_option("--set", so.sets,
                    "override a scene value for every configuration: /json/pointer=VALUE (repeatable)");
  study->add_option(
      "--knobs", knobs_list,
      "comma-separated subset of: resolution, dt, solver, preconditioner, stiffness_reuse, model, depth, attenuation, mu, "
      "share_ramp, cancel_elastic, stiffness_share (named as the scene keys they set)");
  study->add_option("--values", value_lists,
                    "KNOB=V1,V2,… replaces a knob's values (repeatable). resolution and dt take multipliers of the "
                    "scene's mesh spacing and time step (dt=2,1,0.5: 2Δt, Δt, Δt/2); solver TOL/MAXITER (1e-4/60); "
                    "attenuation, mu, share_ramp, stiffness_share fractions in [0, 1]; stiffness_reuse an angle (rad); "
                    "preconditioner, model, depth, cancel_elastic one of their names");
  study->add_option("--duration", so.duration, "simulated seconds per configuration (default: the scene's)")
      ->check(app::positive());
  study->add_option("--backend", so.backend, "off-screen GL for the plot: osmesa | egl")
      ->capture_default_str()
      ->check(CLI::IsMember({"osmesa", "egl"}));
  study->add_flag("--no-images", no_images, "no accuracy_vs_time.png");
  study_error = study
                          ->add_option("--error", so.error,
                                       "error of the Pareto front and the plot: force | displacement (better for "
                                       "body-body scenes, whose net contact force is chaotic)")
                          ->capture_default_str()
                          ->check(CLI::IsMember({"force", "displacement"}));
  study
      ->add_option("--threads", threads,
                   "threads for the FEM solve of every configuration (timings change, results do not)")
      ->check(app::in_range(1, 64));
  study->add_flag("-q,--quiet", so.quiet, "no progress output");

  }

  void add_hertz_claims_demo() {
  hertz = app.add_subcommand("hertz",
                                   "Rigid sphere into an elastic block, per mesh spacing, against Hertz: "
                                   "DIR/hertz.csv, hertz_curves.csv, hertz.md, hertz.png");
  hertz->add_option("SCENE", ho.scene, "indentation scene (one body, a probe)")->capture_default_str();
  hertz->add_option("--out", ho.out, "output folder")->capture_default_str();
  hertz->add_option("--set", ho.sets, "override a scene value: /json/pointer=VALUE (repeatable)");
  hertz->add_option("--h", ho.h, "mesh spacings in m (default 0.005 0.004 0.0032 0.0025)")
      ->delimiter(',')
      ->check(app::positive());
  hertz->add_option("--backend", ho.backend, "osmesa | egl")
      ->capture_default_str()
      ->check(CLI::IsMember({"osmesa", "egl"}));
  hertz->add_flag("--no-images", no_images, "no hertz.png");
  hertz->add_flag("-q,--quiet", ho.quiet, "no progress output");

  claims = app.add_subcommand(
      "claims",
      "Each method over its own parameter: smoothness against residual penetration, the baselines' stable k: "
      "DIR/claims.csv, stable_k.csv, claims.md, trade_off.png/.svg");
  claims->add_option("SCENE", co.scene, "scene with a probe or a body-body pair (.json)")->required();
  claims->add_option("--out", co.out, "output folder")->capture_default_str();
  claims->add_option("--set", co.sets, "override a scene value: /json/pointer=VALUE (repeatable)");
  claims->add_option("--duration", co.duration, "simulated seconds (default: the scene's)")->check(app::positive());
  claims->add_option("--backend", co.backend, "osmesa | egl")
      ->capture_default_str()
      ->check(CLI::IsMember({"osmesa", "egl"}));
  claims->add_flag("--no-images", no_images, "no trade_off.png");
  claims->add_flag("-q,--quiet", co.quiet, "no progress output");

  demo = app.add_subcommand("demo", "Render the kidney-probe scene (scenes/fig6_kidney_probe.json)");
  demo->add_option("--out", demo_out, "output folder")->capture_default_str();
  demo->add_option("--frames", frames, "number of frames")->check(app::in_range(1, 10000000));
  demo->add_option("--backend", ro.backend, "osmesa | egl")
      ->capture_default_str()
      ->check(CLI::IsMember({"osmesa", "egl"}));

  }

  // The study's options checked against the mode (--plan, --job, --collect or in process).
  int do_study() {
    std::stringstream ks(knobs_list);
    for (std::string k; std::getline(ks, k, ',');)
      if (!k.empty()) so.knobs.push_back(k);
    for (const auto& v : value_lists) {
      const auto eq = v.find('=');
      if (eq == std::string::npos || eq == 0) throw sim::InputError("--values " + v + ": expected KNOB=V1,V2,…");
      std::stringstream vs(v.substr(eq + 1));
      auto& dst = so.values[v.substr(0, eq)];
      for (std::string x; std::getline(vs, x, ',');)
        if (!x.empty()) dst.push_back(x);
    }
    so.images = !no_images;
    so.out_given = study_out->count() > 0;
    so.error_given = study_error->count() > 0;
    if (!so.collect.empty() || so.job > 0) {
      if (!so.scene.empty())
        throw sim::InputError("study: SCENE is not taken with --job or --collect (the plan names it)");
      for (const char* o : {"--set", "--knobs", "--values", "--duration", "--threads"})
        if (study->get_option(o)->count() > 0)
          throw sim::InputError(std::string("study: ") + o +
                                " is not taken with --job or --collect (the plan fixes it)");
      if (so.job > 0 && so.plan.empty()) throw sim::InputError("study --job: expected --plan DIR");
      if (!so.collect.empty() && (so.job > 0 || !so.plan.empty()))
        throw sim::InputError("study --collect: expected neither --plan nor --job");
    } else if (so.scene.empty()) {
      throw sim::InputError("study: expected a SCENE (or --plan DIR --job K, or --collect DIR)");
    }
    if (threads > 0) so.sets.push_back("/simulation/solver/threads=" + std::to_string(threads));
    return app::run_study(so);
  }

  // run, compare and demo: the command line's settings as overrides of the scene, then the run.
  int do_run(int argc, char** argv) {
    // Before the scene loads (meshing can take seconds): a signal from then on stops cleanly.
    app::install_interrupt_handler();
    if (*demo) {
      file = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/fig6_kidney_probe.json";
      ro.out = demo_out;
    }
    // Before the scene loads: a missing ffmpeg or a bad path is one line, before any work.
    if (!ro.video.empty()) {
#ifdef SOFTCONTACT_HAVE_RENDER
      (void)render::VideoEncoder::check(ro.video);
#else
      throw sim::InputError("--video: this build has no renderer");
#endif
    }
    if (frames > 0) sets.push_back("/render/frames=" + std::to_string(frames));
    if (width > 0) sets.push_back("/render/width=" + std::to_string(width));
    if (height > 0) sets.push_back("/render/height=" + std::to_string(height));
    if (no_hud) sets.push_back("/render/hud=false");
    if (threads > 0) sets.push_back("/simulation/solver/threads=" + std::to_string(threads));
    if (!method.empty()) sets.push_back("/simulation/method=\"" + method + "\"");
    const sim::Scene scene = app::load_scene(file, sets);
    ro.command_line = command_line(argc, argv);
    ro.overrides = sets;
    ro.images = !no_images;
    ro.compare = compare->parsed();
    ro.methods = ro.compare ? parse_methods(methods) : std::vector<sim::Method>{scene.world.response.method};
    return app::run_scene(scene, ro);
  }

  int dispatch(int argc, char** argv) {
    // A signal while a child (TetGen) runs stops it, and the command, cleanly (exit 1).
    sim::set_process_cancel(&app::interrupted);
    if (*info || *mesh) app::install_interrupt_handler();
    if (*info) return app::run_info(file, sets);
    if (*mesh && mesh_from->count() > 0) {
      mfo.out = mesh_out;
      return app::run_mesh_from(mfo);
    }
    if (*mesh) return app::run_mesh_shape(shape, h, mesher, mesh_out);
    if (*diff) {
      dop.detect_antialiasing = !count_aa;
      return app::run_diff(dop);
    }
    app::install_interrupt_handler();  // the commands below stop cleanly on a signal
    if (*claims) {
      co.images = !no_images;
      return app::run_claims(co);
    }
    if (*hertz) {
      ho.images = !no_images;
      return app::run_hertz(ho);
    }
    if (*study) return do_study();
    if (*run || *compare || *demo) return do_run(argc, argv);
    return 0;
  }
};

}  // namespace

int main(int argc, char** argv) {
#ifdef SOFTCONTACT_HAVE_TETGEN
  sim::copyleft::register_tetgen();  // surfaces → tets through the optional TetGen component
#endif
  Cli cli;
  try {
    cli.app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return cli.app.exit(e);  // --help, --version
    std::cerr << "softcontact: " << e.what() << " (see softcontact --help)\n";
    return 2;
  }
  try {
    return cli.dispatch(argc, argv);
  } catch (const sim::InputError& e) {
    std::cerr << "softcontact: " << e.what() << "\n";
    return 2;
  } catch (const sim::Interrupted& e) {
    std::cerr << "softcontact: interrupted (" << e.what() << "); nothing was written\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "softcontact: error: " << e.what() << "\n";
    return 1;
  }
}
