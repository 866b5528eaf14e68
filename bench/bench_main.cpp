// Benchmarks (Google Benchmark): what each stage costs, what accuracy costs, frame output.
// Run with `make bench`; README quotes medians of one side-by-side run (--benchmark_repetitions).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>

#include "sim/mesh/mesher.hpp"
#include "sim/io/scene.hpp"
#ifdef SOFTCONTACT_HAVE_RENDER
#include "render/context.hpp"
#include "render/png_writer.hpp"
#include "render/render_thread.hpp"
#include "render/renderer.hpp"
#include "sim/snapshot.hpp"
#endif

using namespace sim;

namespace {
const std::string kScenes = std::string(SOFTCONTACT_SOURCE_DIR) + "/scenes/";

// One step of a ball under a probe press, by mesh size (arg = lattice spacing in 0.1 mm), for
// the time-per-tet scaling. Every size steps the same simulated window, steps 60–260 (the probe
// arrives at step 50): a fixed iteration count, and each repetition builds its own ball. (The
// library's own count would time a small ball mostly at rest and a large one only right after
// the press.)
void BM_ModelStep(benchmark::State& st, Method m, double share_ramp) {
  WorldConfig wc;
  wc.response.method = m;
  wc.response.share_ramp = share_ramp;
  World w(wc);
  BodyConfig b;
  b.name = "ball";
  b.mesh = mesh_shape(ShapeSpec{"sphere", Vec3(0.03, 0.03, 0.03), st.range(0) * 1e-4});
  b.fixed.assign(b.mesh.V.rows(), 0);
  for (int i = 0; i < b.mesh.V.rows(); ++i) b.fixed[i] = b.mesh.V(i, 2) < -0.025;
  const long tets = b.mesh.T.rows();
  const int id = w.add_body(std::move(b));
  Probe p;
  p.radius = 0.01;
  p.path = ProbePath({{0, Vec3(0, 0, 0.045)}, {0.05, Vec3(0, 0, 0.037)}}, Interp::Linear, false);
  w.set_probe(p);
  w.add_pair(id, kProbe);
  for (int i = 0; i < 60; ++i) w.step();  // in contact
  StageTimes sum;
  long n = 0, iterations = 0, set_changes = 0;
  std::vector<int> last = w.contact(0).colliding, diff;
  for (auto _ : st) {
    const StepReport r = w.step();
    sum += r.ms;
    iterations += r.solver_iterations;
    ++n;
    // Points that joined or left the colliding set this step (both lists ascending).
    const std::vector<int>& now = w.contact(0).colliding;
    diff.clear();
    std::set_symmetric_difference(last.begin(), last.end(), now.begin(), now.end(), std::back_inserter(diff));
    set_changes += static_cast<long>(diff.size());
    last = now;
  }
  st.counters["tets"] = double(tets);
  st.counters["rotate_ms"] = sum.model.rotate / n;
  st.counters["assemble_ms"] = sum.model.assemble / n;
  st.counters["solve_ms"] = sum.model.solve / n;
  st.counters["cg_iterations"] = double(iterations) / n;
  st.counters["set_changes"] = double(set_changes) / n;
}
// Lattice spacings 11, 7, 4.4, 2.8 mm: about 1k, 4k, 16k and 64k tets (`make bench` prints the
// log–log slope of each method's four sizes in summary.txt).
// paper_ramp: stage 3's share ramp at 0.1 of the mean edge (sim/METHOD.md, Listing 1, 7.).
void ball_sizes(benchmark::internal::Benchmark* b) {
  b->Arg(110)->Arg(70)->Arg(44)->Arg(28)->Unit(benchmark::kMillisecond)->Iterations(200);
}
BENCHMARK_CAPTURE(BM_ModelStep, paper, Method::Paper, 0.0)->Apply(ball_sizes);
BENCHMARK_CAPTURE(BM_ModelStep, paper_ramp, Method::Paper, 0.1)->Apply(ball_sizes);
BENCHMARK_CAPTURE(BM_ModelStep, intersected, Method::Intersected, 0.0)->Apply(ball_sizes);

// Contact stages only (detect → depth → penalty → stages 3, 4) on the shipped scenes, per method:
// the time the paper's accuracy costs over the baselines, the model integration excluded.
void BM_SceneStep(benchmark::State& st, const char* scene, Method m, int warm, const char* set = nullptr,
                  const char* set2 = nullptr) {
  std::vector<std::string> overrides;
  for (const char* o : {set, set2})
    if (o) overrides.push_back(o);
  const Scene s = load_scene(kScenes + scene, overrides);
  World w = build_world(s, m);
  for (int i = 0; i < warm; ++i) w.step();
  StageTimes sum;
  long n = 0, iterations = 0;
  for (auto _ : st) {
    StepReport r = w.step();
    sum += r.ms;
    iterations += r.solver_iterations;
    ++n;
  }
  // Per stage, microseconds per step (the sum of the five is the contact pipeline).
  st.counters["detect_us"] = 1e3 * sum.detect / n;
  st.counters["depth_us"] = 1e3 * sum.depth / n;
  st.counters["penalty_us"] = 1e3 * sum.penalty / n;
  st.counters["stage3_us"] = 1e3 * sum.stage3 / n;
  st.counters["stage4_us"] = 1e3 * sum.stage4 / n;
  st.counters["contact_us"] = 1e3 * sum.contact() / n;
  st.counters["integrate_ms"] = sum.integrate / n;
  // integrate's phases (summed over bodies) and the CG iterations, per step.
  st.counters["rotate_ms"] = sum.model.rotate / n;
  st.counters["assemble_ms"] = sum.model.assemble / n;
  st.counters["solve_ms"] = sum.model.solve / n;
  st.counters["cg_iterations"] = double(iterations) / n;
}
BENCHMARK_CAPTURE(BM_SceneStep, fig4_paper, "fig4_two_tumours.json", Method::Paper, 50)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SceneStep, fig4_intersected, "fig4_two_tumours.json", Method::Intersected, 50)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SceneStep, fig4_linear, "fig4_two_tumours.json", Method::Linear, 50)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SceneStep, fig6_paper, "fig6_kidney_probe.json", Method::Paper, 1450)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(50);
BENCHMARK_CAPTURE(BM_SceneStep, fig6_intersected, "fig6_kidney_probe.json", Method::Intersected, 1450)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(50);
// Stage 3's share ramp (an option, sim/METHOD.md Listing 1, 7.): the same window with fewer colliding-set changes.
BENCHMARK_CAPTURE(BM_SceneStep, fig6_paper_ramp, "fig6_kidney_probe.json", Method::Paper, 1450,
                  "/simulation/response/share_ramp=0.1")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(50);
// The stage-2 variant that cancels the standing elastic force, and the stages 3–4 moment
// correction (sim/METHOD.md): what each costs per step beside the printed method.
BENCHMARK_CAPTURE(BM_SceneStep, fig6_paper_cancel, "fig6_kidney_probe.json", Method::Paper, 1450,
                  "/simulation/response/cancel_elastic=true")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(50);
BENCHMARK_CAPTURE(BM_SceneStep, fig6_paper_moment, "fig6_kidney_probe.json", Method::Paper, 1450,
                  "/simulation/response/torque_correction=true")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(50);
BENCHMARK_CAPTURE(BM_SceneStep, fig4_paper_cancel, "fig4_two_tumours.json", Method::Paper, 50,
                  "/simulation/response/cancel_elastic=true")
    ->Unit(benchmark::kMillisecond);
// The ramp at 0.03 of the mean edge, which the study finds as accurate as the printed stage 3 on fig5.
// clang-format off
BENCHMARK_CAPTURE(BM_SceneStep, fig6_paper_ramp0.03, "fig6_kidney_probe.json", Method::Paper, 1450,
                  "/simulation/response/share_ramp=0.03")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(50);
// The lagged stiffness at 1e-3 rad beside the default 1e-2: what the longer lag buys on the same window.
BENCHMARK_CAPTURE(BM_SceneStep, fig6_paper_reuse1e-3, "fig6_kidney_probe.json", Method::Paper, 1450,
                  "/simulation/solver/stiffness_reuse=0.001")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(50);
// clang-format on
// Both cores (solver.threads = 2): the same state bit for bit, wall time side by side.
BENCHMARK_CAPTURE(BM_SceneStep, fig6_paper_2threads, "fig6_kidney_probe.json", Method::Paper, 1450,
                  "/simulation/solver/threads=2")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(50)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_SceneStep, fig4_paper_2threads, "fig4_two_tumours.json", Method::Paper, 50,
                  "/simulation/solver/threads=2")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
// The CG preconditioner, side by side: block Jacobi (its matrix-vector products on the pool)
// against the default SSOR (serial sweeps, fewer iterations); the same tolerance.
BENCHMARK_CAPTURE(BM_SceneStep, fig6_paper_jacobi, "fig6_kidney_probe.json", Method::Paper, 1450,
                  "/simulation/solver/preconditioner=block_jacobi")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(50);
BENCHMARK_CAPTURE(BM_SceneStep, fig4_paper_jacobi, "fig4_two_tumours.json", Method::Paper, 50,
                  "/simulation/solver/preconditioner=block_jacobi")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SceneStep, fig6_paper_jacobi_2threads, "fig6_kidney_probe.json", Method::Paper, 1450,
                  "/simulation/solver/preconditioner=block_jacobi", "/simulation/solver/threads=2")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(50)
    ->UseRealTime();
// Self-collision is an effect the scene pays for only when it asks: fig6 with it on.
BENCHMARK_CAPTURE(BM_SceneStep, fig6_paper_self, "fig6_kidney_probe.json", Method::Paper, 1450,
                  "/simulation/effects/self_collision=true")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(50);

// Does the contact pipeline grow with the contact region or with the body? A kidney meshed at
// spacing arg (0.1 mm), hilum fixed, the fig6 probe (r = 6 mm) held 2 mm into its top: per step,
// stages 1-4 (contact_us), detection, penalty, stages 3 and 4, the colliding points (a finer
// mesh holds more in the same region; make bench prints the cost per point), and one haptic
// evaluation (stage 1 + 2 for the probe).
void BM_ContactScaling(benchmark::State& st, Method m) {
  WorldConfig wc;
  wc.response.method = m;
  World w(wc);
  BodyConfig b;
  b.name = "kidney";
  b.mesh = mesh_shape(ShapeSpec{"kidney", Vec3(1, 1, 1), st.range(0) * 1e-4, "stuffing"});  // as fig6 meshes it
  b.fixed.assign(b.mesh.V.rows(), 0);
  for (int i = 0; i < b.mesh.V.rows(); ++i)
    b.fixed[i] = std::abs(b.mesh.V(i, 0)) < 0.016 && b.mesh.V(i, 1) < -0.012;  // the fig6 hilum box
  double top = -1;
  for (int i = 0; i < b.mesh.V.rows(); ++i)
    if (std::hypot(b.mesh.V(i, 0), b.mesh.V(i, 1) - 0.006) < 0.003) top = std::max(top, b.mesh.V(i, 2));
  const long tets = b.mesh.T.rows();
  const int id = w.add_body(std::move(b));
  Probe p;
  p.radius = 0.006;
  p.friction = 0.1;
  p.path = ProbePath({{0, Vec3(0, 0.006, top + 0.006 - 0.002)}}, Interp::Linear, false);
  w.set_probe(p);
  w.add_pair(id, kProbe);
  w.step();
  StageTimes sum;
  double haptic = 0;
  long n = 0;
  int contacts = 0;
  long colliding = 0;
  for (auto _ : st) {
    const StepReport r = w.step();
    sum += r.ms;
    colliding += r.n_colliding;
    const HapticSample h = w.probe_feedback(w.time() + 5e-4);
    haptic += h.ms;
    contacts = h.n_contacts;
    ++n;
  }
  st.counters["tets"] = double(tets);
  st.counters["probe_contacts"] = contacts;
  st.counters["contact_us"] = 1e3 * sum.contact() / n;
  st.counters["detect_us"] = 1e3 * sum.detect / n;
  st.counters["penalty_us"] = 1e3 * sum.penalty / n;
  st.counters["stage3_us"] = 1e3 * sum.stage3 / n;
  st.counters["stage4_us"] = 1e3 * sum.stage4 / n;
  st.counters["colliding"] = double(colliding) / n;
  st.counters["haptic_us"] = 1e3 * haptic / n;
}
BENCHMARK_CAPTURE(BM_ContactScaling, paper, Method::Paper)
    ->Arg(50)
    ->Arg(25)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10);
BENCHMARK_CAPTURE(BM_ContactScaling, intersected, Method::Intersected)
    ->Arg(50)
    ->Arg(25)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10);

// Simulate only what the scene calls for: a large idle body beside the fig5 scene.
void BM_IdleBody(benchmark::State& st) {
  Scene s = load_scene(kScenes + "fig5_force_continuity.json");
  if (st.range(0)) {
    BodyConfig big;
    big.name = "idle";
    big.mesh = mesh_shape(ShapeSpec{"kidney", Vec3(1, 1, 1), 0.004, "stuffing"});
    big.mesh.V.col(0).array() += 0.2;
    s.bodies.push_back(std::move(big));
  }
  World w = build_world(s);
  for (int i = 0; i < 400; ++i) w.step();
  for (auto _ : st) benchmark::DoNotOptimize(w.step());
  st.counters["bodies"] = double(s.bodies.size());
}
// The decoupled haptic loop's evaluation (probe detection + depth + stage 2 against the latest
// deformation) on fig6 with the probe on the kidney: what a 1 kHz tick costs.
void BM_HapticFeedback(benchmark::State& st) {
  const Scene s = load_scene(kScenes + "fig6_kidney_probe.json");
  World w = build_world(s);
  for (int i = 0; i < 1450; ++i) w.step();
  int contacts = 0, i = 0;
  for (auto _ : st) {
    // Ten ticks within the next step: the probe moves on, the bodies stay where the last step left them.
    const HapticSample h = w.probe_feedback(w.time() + 1e-4 * (1 + i++ % 10));
    contacts = h.n_contacts;
    benchmark::DoNotOptimize(h.force);
  }
  st.counters["probe_contacts"] = contacts;
}
BENCHMARK(BM_HapticFeedback)->Unit(benchmark::kMicrosecond);

// A fixed window (steps 400–600, the probe on the tumour): the library's own iteration count would
// run on into later phases of the path, a different window from run to run.
BENCHMARK(BM_IdleBody)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(200);

#ifdef SOFTCONTACT_HAVE_RENDER
// Frame output: render (4× MSAA, HUD) + PNG encode on the worker thread + atomic write, 1280×720.
void BM_FrameOutput(benchmark::State& st) {
  const Scene s = load_scene(kScenes + "fig6_kidney_probe.json");
  World w = build_world(s);
  StepReport r;
  for (int i = 0; i < 480; ++i) r = w.step();
  const FrameSnapshot snap = make_snapshot(w, r);
  auto ctx = render::create_context(st.range(0) ? "egl" : "osmesa");
  render::Renderer R(*ctx);
  render::RenderOptions o;
  render::Panel p;
  p.frame = &snap;
  p.camera = render::frame_all(snap, 35, 16.0 / 9);
  p.hud.scene = "bench";
  p.hud.force_history.assign(300, 0.5f);
  const std::string dir = std::string(SOFTCONTACT_BINARY_DIR) + "/bench_frames";
  std::filesystem::create_directories(dir);
  render::PngWriter wr(4);
  int k = 0;
  for (auto _ : st) {  // as `softcontact run` does: a written frame's buffer is reused
    render::Image img = wr.spare();
    R.render_into({p}, o, img);
    wr.push(dir + "/f" + std::to_string(k++ % 8) + ".png", std::move(img));
  }
  wr.finish();
  st.counters["fps"] = benchmark::Counter(double(k), benchmark::Counter::kIsRate);
  st.counters["encode_ms"] = wr.encode_ms() / k;
}
BENCHMARK(BM_FrameOutput)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(40);

// A frame sequence as `softcontact run` writes one: the scene's steps of a frame (fig6 from the
// probe's press, 33 steps a frame at 30 fps), its snapshot, the render (4× MSAA, HUD) and the PNG
// on the writer thread. Argument 0: the frame drawn on the stepping thread, which waits for it;
// 1: on a render thread (render::RenderThread, as run does since it has one), the next frame's
// steps running meanwhile. An iteration is a frame; the same frames for both.
void BM_FrameSequence(benchmark::State& st) {
  const Scene s = load_scene(kScenes + "fig6_kidney_probe.json");
  World w = build_world(s);
  StepReport r;
  for (int i = 0; i < 1200; ++i) r = w.step();
  const int spf = s.steps_per_frame();
  const bool threaded = st.range(0) != 0;
  const std::string dir = std::string(SOFTCONTACT_BINARY_DIR) + "/bench_frames";
  std::filesystem::create_directories(dir);
  render::PngWriter wr(4);
  std::unique_ptr<render::GlContext> ctx;
  std::unique_ptr<render::Renderer> here;
  std::unique_ptr<render::RenderThread> there;
  if (threaded) there = std::make_unique<render::RenderThread>("osmesa");
  else ctx = render::create_context("osmesa"), here = std::make_unique<render::Renderer>(*ctx);
  const render::RenderOptions o;
  render::Camera cam;
  int k = 0;
  double step_ms = 0;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    for (int i = 0; i < spf; ++i) r = w.step();
    step_ms += ms_between(t0);
    FrameSnapshot snap = make_snapshot(w, r);
    if (k == 0) cam = render::frame_all(snap, 35, 16.0 / 9);
    const std::string path = dir + "/s" + std::to_string(k++ % 8) + ".png";
    auto draw = [&wr, &o, cam, path, snap = std::move(snap)](render::Renderer& R) {
      render::Panel p;
      p.frame = &snap;
      p.camera = cam;
      p.hud.scene = "bench";
      render::Image img = wr.spare();
      R.render_into({p}, o, img);
      wr.push(path, std::move(img));
    };
    if (threaded) there->post(std::move(draw));
    else draw(*here);
  }
  if (there) there->finish();
  wr.finish();
  st.counters["fps"] = benchmark::Counter(double(k), benchmark::Counter::kIsRate);
  st.counters["step_ms"] = step_ms / (double(k) * spf);
}
BENCHMARK(BM_FrameSequence)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(20);

void BM_RenderOnly(benchmark::State& st) {
  const Scene s = load_scene(kScenes + "fig6_kidney_probe.json");
  World w = build_world(s);
  StepReport r = w.step();
  const FrameSnapshot snap = make_snapshot(w, r);
  auto ctx = render::create_context("osmesa");
  render::Renderer R(*ctx);
  render::RenderOptions o;
  o.msaa_samples = int(st.range(0));
  o.hud = false;
  render::Panel p;
  p.frame = &snap;
  p.camera = render::frame_all(snap, 35, 16.0 / 9);
  // Second argument 1: into one reused image (as `softcontact run` renders); 0: a fresh image a
  // frame (3.7 MB allocated, zero-filled and faulted in each time).
  render::Image img;
  for (auto _ : st) {
    if (st.range(1)) R.render_into({p}, o, img);
    else img = R.render({p}, o);
    benchmark::DoNotOptimize(img.rgba.data());
  }
}
BENCHMARK(BM_RenderOnly)
    ->Args({0, 1})
    ->Args({0, 0})
    ->Args({4, 1})
    ->Args({4, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(30);
#endif
}  // namespace

BENCHMARK_MAIN();
