// The `softcontact` Python module: a thin face over the same libraries as the CLI (sim/, render/,
// app/'s cli), nothing implemented twice. Scenes load with the CLI's validation, worlds step with
// the GIL released, state comes back as NumPy copies, render() draws with the CLI's renderer and
// run() is the CLI's `run`.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <type_traits>

#include "app/runner.hpp"
#include "app/version.hpp"
#include "python/arrays.hpp"
#include "python/world.hpp"
#include "render/render_thread.hpp"
#include "render/renderer.hpp"
#include "render/video_encoder.hpp"
#ifdef SOFTCONTACT_HAVE_TETGEN
#include "sim/copyleft/tetgen.hpp"
#endif

namespace py = pybind11;
using namespace pybind11::literals;
using softcontact_py::PyScene;
using softcontact_py::PyWorld;

namespace {

// The first value under v that JSON cannot hold (NaN, an infinity, a type json does not write),
// as "where/pointer: what"; "" when there is none.
std::string first_non_json(py::handle v, const std::string& where) {
  if (v.is_none() || py::isinstance<py::bool_>(v) || py::isinstance<py::int_>(v) || py::isinstance<py::str>(v))
    return "";
  if (py::isinstance<py::float_>(v)) {
    const double d = v.cast<double>();
    return std::isfinite(d) ? "" : where + ": expected a finite number, got " + std::string(py::str(v));
  }
  if (py::isinstance<py::dict>(v)) {
    for (auto [k, x] : v.cast<py::dict>()) {
      if (!py::isinstance<py::str>(k)) return where + ": expected str keys, got a " +
                                              std::string(py::str(k.get_type().attr("__name__")));
      std::string key = k.cast<std::string>(), esc;  // JSON pointer escapes: ~ as ~0, / as ~1
      for (char c : key) esc += c == '~' ? "~0" : c == '/' ? "~1" : std::string(1, c);
      if (std::string e = first_non_json(x, where + "/" + esc); !e.empty()) return e;
    }
    return "";
  }
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    size_t i = 0;
    for (auto x : v)
      if (std::string e = first_non_json(x, where + "/" + std::to_string(i++)); !e.empty()) return e;
    return "";
  }
  return where + ": expected a JSON value (None, bool, int, float, str, list, dict), got a " +
         std::string(py::str(v.get_type().attr("__name__")));
}

// v written as JSON text; what cannot be is a ValueError naming where it is.
std::string json_text(py::handle v, const std::string& where) {
  if (std::string e = first_non_json(v, where); !e.empty()) throw sim::InputError(e);  // SceneError
  return py::module_::import("json").attr("dumps")(v, "allow_nan"_a = false).cast<std::string>();
}

// {"/simulation/dt": 5e-4, "render.hud": False} or ["/simulation/dt=5e-4"] → POINTER=VALUE strings;
// a dict's values are written as JSON (None removes the key, as --set X=null does).
std::vector<std::string> override_list(py::handle o) {
  std::vector<std::string> out;
  if (o.is_none()) return out;
  if (py::isinstance<py::dict>(o)) {
    for (auto [k, v] : o.cast<py::dict>()) {
      if (!py::isinstance<py::str>(k)) throw py::value_error("overrides: expected JSON pointers (str) as keys");
      out.push_back(k.cast<std::string>() + "=" + json_text(v, "overrides[" + k.cast<std::string>() + "]"));
    }
    return out;
  }
  if (py::isinstance<py::str>(o)) throw py::value_error("overrides: expected a dict or a list of \"POINTER=VALUE\"");
  try {
    return o.cast<std::vector<std::string>>();
  } catch (const py::cast_error&) {
    throw py::value_error("overrides: expected a dict or a list of \"POINTER=VALUE\"");
  }
}

// Where a scene comes from and its overrides, not yet parsed.
PyScene source_of(py::handle source, py::handle overrides, py::handle base_dir) {
  PyScene s;
  s.overrides = override_list(overrides);
  if (py::isinstance<PyScene>(source)) {
    const PyScene& from = source.cast<const PyScene&>();
    s.path = from.path, s.text = from.text, s.name_for_errors = from.name_for_errors;
    auto extra = s.overrides;
    s.overrides = from.overrides;
    s.overrides.insert(s.overrides.end(), extra.begin(), extra.end());
  } else if (py::isinstance<py::dict>(source)) {
    s.text = json_text(source, "source");
    // Relative mesh and path files resolve against base_dir (default: the working directory).
    const std::string base = base_dir.is_none() ? "." : py::str(py::module_::import("os").attr("fspath")(base_dir));
    s.name_for_errors = base + "/<dict>";
  } else if (py::isinstance<py::str>(source) || py::hasattr(source, "__fspath__")) {
    s.path = py::str(py::module_::import("os").attr("fspath")(source));
  } else {
    throw py::value_error("source: expected a scene file's path, a scene dict or a Scene");
  }
  return s;
}

PyScene load(py::handle source, py::handle overrides, py::handle base_dir) {
  PyScene s = source_of(source, overrides, base_dir);
  {
    py::gil_scoped_release nogil;  // meshing a procedural body can take seconds
    s.scene = softcontact_py::reload(s);
  }
  // The loader's warnings (e.g. a body a kilometre across) as Python warnings, not on stderr.
  for (const std::string& w : s.scene->warnings)
    if (PyErr_WarnEx(PyExc_UserWarning, w.c_str(), 1) != 0) throw py::error_already_set();
  return s;
}

// One renderer for the module, on a thread of its own (a GL context is current on one thread):
// render() may be called from any Python thread. Dropped at exit, before the interpreter goes.
std::mutex g_render_m;
std::unique_ptr<render::RenderThread> g_render;

void check_backend(const std::string& backend) {
  if (backend != "osmesa" && backend != "egl")
    throw py::value_error("backend: expected 'osmesa' or 'egl', got '" + backend + "'");
}

py::array_t<uint8_t> render_world(const PyWorld& w, std::optional<int> width, std::optional<int> height,
                                  std::optional<bool> hud, const std::string& backend) {
  check_backend(backend);
  const sim::Scene& sc = *w.scene().scene;
  render::RenderOptions ro;
  static_cast<sim::DrawOptions&>(ro) = sc.render;
  ro.columns = 1;
  if (width) ro.width = *width;
  if (height) ro.height = *height;
  if (hud) ro.hud = *hud;
  if (ro.width < 16 || ro.width > 8192) throw py::value_error("width: expected 16 … 8192 pixels");
  if (ro.height < 16 || ro.height > 8192) throw py::value_error("height: expected 16 … 8192 pixels");
  auto [snap, info] = w.frame();
  render::Image img;
  {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lk(g_render_m);
    if (g_render && g_render->backend() != backend) g_render.reset();
    if (!g_render) g_render = std::make_unique<render::RenderThread>(backend);
    render::Panel p;
    p.frame = &snap;
    p.camera = render::scene_camera(sc.render.camera, sc.render, snap, double(ro.width) / ro.height);
    p.hud = std::move(info);
    img = g_render->call([&](render::Renderer& r) { return r.render({p}, ro); });
  }
  py::array_t<uint8_t> a({static_cast<py::ssize_t>(img.height), static_cast<py::ssize_t>(img.width), py::ssize_t(4)});
  std::memcpy(a.mutable_data(), img.rgba.data(), img.rgba.size());
  return a;
}

// run()'s keyword arguments after scene and out, with their defaults (the docstring's list).
struct PyRunArgs {
  std::optional<int> frames, width, height;
  std::optional<bool> hud;
  std::optional<std::string> method;
  bool images = true, quiet = true;
  std::string backend = "osmesa";
  py::object overrides = py::none();
  std::string video, vtk, sheet;
  std::vector<int> sheet_frames;
};

// Each keyword cast to its field's type; an unknown one or a wrong type raises TypeError naming it.
PyRunArgs run_args(const py::kwargs& kw) {
  PyRunArgs a;
  auto take = [&](const char* key, auto& field) {
    if (!kw.contains(key)) return;
    try {
      field = kw[key].template cast<std::remove_reference_t<decltype(field)>>();
    } catch (const py::cast_error&) {
      throw py::type_error(std::string("run(): ") + key + ": unexpected type " +
                           py::str(py::type::handle_of(kw[key]).attr("__name__")).cast<std::string>());
    }
  };
  take("frames", a.frames), take("width", a.width), take("height", a.height), take("hud", a.hud);
  take("method", a.method), take("images", a.images), take("quiet", a.quiet), take("backend", a.backend);
  take("video", a.video), take("vtk", a.vtk), take("sheet", a.sheet), take("sheet_frames", a.sheet_frames);
  if (kw.contains("overrides")) a.overrides = kw["overrides"];
  static const char* known[] = {"frames", "width", "height", "hud",   "method", "images",      "quiet",
                                "backend", "overrides", "video", "vtk",   "sheet",  "sheet_frames"};
  for (auto item : kw) {
    const std::string k = py::str(item.first);
    if (std::find_if(std::begin(known), std::end(known), [&](const char* n) { return k == n; }) == std::end(known))
      throw py::type_error("run() got an unexpected keyword argument '" + k + "'");
  }
  return a;
}

void run(py::handle source, const std::string& out, const py::kwargs& kw) {
  const PyRunArgs a = run_args(kw);
  check_backend(a.backend);
  // Parsed once, below, with the CLI's extra settings (as the CLI loads it).
  const PyScene s = source_of(source, a.overrides, py::none());
  // The CLI's own options, as the overrides it would add (so run.json records them the same way).
  std::vector<std::string> extra;
  if (a.frames) extra.push_back("/render/frames=" + std::to_string(*a.frames));
  if (a.width) extra.push_back("/render/width=" + std::to_string(*a.width));
  if (a.height) extra.push_back("/render/height=" + std::to_string(*a.height));
  if (a.hud) extra.push_back(std::string("/render/hud=") + (*a.hud ? "true" : "false"));
  if (a.method) extra.push_back("/simulation/method=\"" + *a.method + "\"");
  app::RunOptions ro;
  ro.out = out;
  ro.backend = a.backend;
  ro.images = a.images;
  ro.quiet = a.quiet;
  ro.video = a.video;
  ro.vtk = a.vtk;
  ro.sheet = a.sheet;
  ro.sheet_frames = a.sheet_frames;
  if (!a.video.empty()) render::VideoEncoder::check(a.video);  // before any work, as the CLI
  ro.overrides = s.overrides;
  ro.overrides.insert(ro.overrides.end(), extra.begin(), extra.end());
  ro.command_line =
      "python: softcontact.run(" + (s.path.empty() ? std::string("<dict>") : s.path) + ", out=" + out + ")";
  int code = 0;
  {
    py::gil_scoped_release nogil;
    const auto scene = softcontact_py::reload(s, extra);
    ro.methods = {scene->world.response.method};
    code = app::run_scene(*scene, ro);
  }
  if (code != 0)
    throw std::runtime_error("softcontact.run: the run in " + out +
                             " failed or was interrupted (its message is above; run.json says which)");
}


void bind_scene(py::module_& m) {
  py::class_<PyScene>(m, "Scene", "A validated scene (load it with softcontact.load_scene).")
      .def_property_readonly("name", [](const PyScene& s) { return s.scene->name; })
      .def_property_readonly("description", [](const PyScene& s) { return s.scene->description; })
      .def_property_readonly(
          "path", [](const PyScene& s) { return s.path; }, "The scene file ('' for a dict).")
      .def_property_readonly(
          "overrides", [](const PyScene& s) { return s.overrides; },
          "The overrides applied, as POINTER=VALUE strings (as --set takes them).")
      .def_property_readonly(
          "dt", [](const PyScene& s) { return s.scene->world.dt; }, "Time step, s.")
      .def_property_readonly(
          "duration", [](const PyScene& s) { return s.scene->duration; }, "Simulated time, s.")
      .def_property_readonly(
          "steps", [](const PyScene& s) { return s.scene->run_steps(); }, "Steps of a rendered run of this scene.")
      .def_property_readonly(
          "frames", [](const PyScene& s) { return s.scene->frames(); }, "Frames of a rendered run.")
      .def_property_readonly(
          "steps_per_frame", [](const PyScene& s) { return s.scene->steps_per_frame(); },
          "Steps between two frames: round(1 / (fps dt)).")
      .def_property_readonly(
          "method", [](const PyScene& s) { return sim::method_name(s.scene->world.response.method); },
          "The response method: paper, intersected, linear or exponential.")
      .def_property_readonly(
          "body_names",
          [](const PyScene& s) {
            std::vector<std::string> n;
            for (const auto& b : s.scene->bodies) n.push_back(b.name);
            return n;
          },
          "Body names, in index order.")
      .def_property_readonly(
          "has_probe", [](const PyScene& s) { return s.scene->probe.has_value(); }, "Whether the scene has a probe.")
      .def_property_readonly(
          "document",
          [](const PyScene& s) { return py::module_::import("json").attr("loads")(s.scene->normalized.dump()); },
          "The validated document with every default filled in (a dict; it loads as the same scene).")
      .def("__repr__", [](const PyScene& s) {
        return "<softcontact.Scene '" + s.scene->name + "': " + std::to_string(s.scene->bodies.size()) + " bodies, " +
               std::to_string(s.scene->run_steps()) + " steps of " + std::to_string(s.scene->world.dt) + " s>";
      });

  m.def("load_scene", &load, "source"_a, "overrides"_a = py::none(), "base_dir"_a = py::none(),
        "load_scene(source, overrides=None, base_dir=None) -> Scene\n\n"
        "source: a scene file's path (or a run.json), a dict holding a scene document, or a Scene to load again.\n"
        "overrides: {'/simulation/dt': 5e-4, ...} (values as JSON; None removes the key) or ['/simulation/dt=5e-4'], "
        "applied as the CLI's --set.\nbase_dir: where a dict's relative mesh and path files are (default: the "
        "working directory).\nRaises SceneError (a ValueError) with the CLI's one-line message: file, JSON pointer, "
        "what was expected.");
}

void bind_probe_path(py::module_& m) {
  py::class_<sim::ProbePath>(m, "ProbePath", "A probe path: keyframes, interpolation, looping (the scene's own class).")
      .def(
          "position", [](const sim::ProbePath& p, double t) { return softcontact_py::vec3_array(p.position(t)); },
          "t"_a, "Position at time t (m).")
      .def(
          "velocity", [](const sim::ProbePath& p, double t) { return softcontact_py::vec3_array(p.velocity(t)); },
          "t"_a, "Velocity at time t (m/s): the interpolant's exact derivative.")
      .def_property_readonly(
          "keys",
          [](const sim::ProbePath& p) {
            py::array_t<double> a({static_cast<py::ssize_t>(p.keys().size()), py::ssize_t(4)});
            for (size_t i = 0; i < p.keys().size(); ++i) {
              a.mutable_at(i, 0) = p.keys()[i].t;
              for (int c = 0; c < 3; ++c) a.mutable_at(i, c + 1) = p.keys()[i].p[c];
            }
            return a;
          },
          "(K, 4) float64 copy: rows t, x, y, z.")
      .def_property_readonly(
          "interp",
          [](const sim::ProbePath& p) { return p.interp() == sim::Interp::Linear ? "linear" : "catmull_rom"; },
          "'linear' or 'catmull_rom'.")
      .def_property_readonly("loop", &sim::ProbePath::loop, "Whether the path repeats.");
}

void bind_world(py::module_& m) {
  py::class_<PyWorld>(m, "World",
                      "World(scene, method=None): the scene's bodies, probe and pairs, ready to step.\n\nscene: a Scene, or what load_scene takes (a path or a dict).\n"
                      "method: 'paper', 'intersected', 'linear' or 'exponential' (default: the scene's).\n"
                      "Arrays returned are copies. Thread use: step() releases the GIL; readers wait for a "
                      "running step; set_probe() may be called from any thread at any time.")
      .def(py::init([](py::handle scene, const std::optional<std::string>& method) {
             // A Scene, or whatever load_scene takes (a path, a dict), loaded as it would load it.
             if (py::isinstance<PyScene>(scene)) return std::make_unique<PyWorld>(scene.cast<const PyScene&>(), method);
             return std::make_unique<PyWorld>(load(scene, py::none(), py::none()), method);
           }),
           "scene"_a, "method"_a = py::none())
      .def("cancel", &PyWorld::cancel,
           "cancel(): stops a running step() after its current step, from any thread, without waiting; that "
           "step() raises Cancelled and the world can step on. With no step() running, the next one raises at once. "
           "Ctrl-C stops step() on the main thread only: a stepping thread is stopped with cancel().")
      .def("step", &PyWorld::step, "n"_a = 1,
           "step(n=1) -> dict: n time steps with the GIL released; returns the last step's report (t, step, "
           "probe_force, n_colliding, n_border, n_stage4, max_depth, ..., ms: stage times). n: 1 ... 2**31 - 1 "
           "- steps. Ctrl-C (on the main thread) or cancel() (from any) stops between steps. A NumericalError stops the world: stepping it again raises the same error.")
      .def_property_readonly("t", &PyWorld::t, "Simulated time, s.")
      .def_property_readonly("steps", &PyWorld::steps, "Steps done.")
      .def_property_readonly("dt", &PyWorld::dt, "Time step, s.")
      .def_property_readonly("method", &PyWorld::method, "The response method this world uses.")
      .def_property_readonly("scene", &PyWorld::scene, py::return_value_policy::copy, "The Scene it was built from.")
      .def_property_readonly("body_names", &PyWorld::body_names, "Body names, in index order.")
      .def("state_hash", &PyWorld::state_hash, "FNV-1a over t and every body's positions and velocities (bits).")
      .def("vertices", &PyWorld::vertices, "body"_a, "(V, 3) float64: current positions, m.")
      .def("rest_vertices", &PyWorld::rest_vertices, "body"_a, "(V, 3) float64: rest positions, m.")
      .def("tets", &PyWorld::tets, "body"_a, "(T, 4) int32: the tetrahedra's vertex indices.")
      .def("faces", &PyWorld::faces, "body"_a, "(F, 3) int32: boundary triangles.")
      .def("colliding", &PyWorld::colliding, "body"_a, "int32 vertex indices: the colliding points of the last step.")
      .def("border", &PyWorld::border, "body"_a, "int32 vertex indices: stage 4's border points of the last step.")
      .def("stage4", &PyWorld::stage4, "body"_a,
           "int32 vertex indices: points stage 4 gave a force, last step, in the order it visited them.")
      .def("depths", &PyWorld::depths, "body"_a, "float64 per colliding point: penetration depth, m.")
      .def("response_forces", &PyWorld::response_forces, "body"_a,
           "(V, 3) float64: the response force on each vertex after stages 2-4 of the last step, N.")
      .def_property_readonly("feedback_force", &PyWorld::feedback_force,
                             "(3,) float64: the probe's haptic feedback force of the last step, N.")
      .def_property_readonly("report", &PyWorld::report, "The last step's report (as step() returns it).")
      .def_property_readonly("stage_times", &PyWorld::stage_times, "The last step's stage times, ms.")
      .def_property_readonly("has_probe", &PyWorld::has_probe, "Whether the scene has a probe.")
      .def_property_readonly("probe_radius", &PyWorld::probe_radius, "The probe's radius, m.")
      .def_property(
          "probe_position", &PyWorld::probe_position, [](PyWorld& w, py::handle p) { w.set_probe(p, py::none()); },
          "Get: where the probe is now (m). Set: where the next step moves it; the velocity of eq. (1) is then "
          "the backward difference (p - now) / dt. A step with no new position leaves the probe there, at rest.")
      .def("set_probe", &PyWorld::set_probe, "position"_a, "velocity"_a = py::none(),
           "set_probe(position, velocity=None): the next step moves the probe to position (m) with velocity "
           "(m/s; default: the backward difference). From then on the probe follows the script, not its path.")
      .def("feedback", &PyWorld::feedback,
           "feedback() -> (t, force): the last finished step's time (s) and feedback force on the probe (N), read "
           "without waiting for a running step (a device thread at its own rate; examples/device_driver.py).")
      .def("set_probe_path", &PyWorld::set_probe_path, "keys"_a, "interp"_a = "linear", "loop"_a = false,
           "set_probe_path(keys, interp='linear', loop=False): keys a (K, 4) array of rows t, x, y, z (s, m) or a "
           "CSV file 't,x,y,z'; interp 'linear' or 'catmull_rom'. The probe jumps to the path at the current time.")
      .def_property_readonly("probe_path", &PyWorld::probe_path, "The probe's path (a copy).")
      .def("__repr__", [](const PyWorld& w) {
        return "<softcontact.World '" + w.scene().scene->name + "' (" + w.method() + "): t = " + std::to_string(w.t()) +
               " s>";
      });
}

void bind_render_and_run(py::module_& m) {
  m.def("render", &render_world, "world"_a, "width"_a = py::none(), "height"_a = py::none(), "hud"_a = py::none(),
        "backend"_a = "osmesa",
        "render(world, width=None, height=None, hud=None, backend='osmesa') -> (H, W, 4) uint8\n\n"
        "The world's current state drawn by the CLI's renderer (defaults: the scene's render block). Rows top "
        "down. The GIL is released while drawing.");
  m.def("run", &run, "scene"_a, "out"_a,
        "run(scene, out, frames=None, width=None, height=None, hud=None, method=None, images=True, quiet=True, "
        "backend='osmesa', overrides=None, video='', vtk='', sheet='', sheet_frames=[])\n\n"
        "What `softcontact run` does: frames, forces.csv and run.json in out. scene: a Scene, a path or a dict; "
        "video: FILE.mp4|.webm|.gif encoded by ffmpeg; vtk: a folder for the ParaView series; sheet: a .png "
        "contact sheet of sheet_frames (0-based; empty: four spread over the run). "
        "Raises SceneError for a bad scene, RuntimeError if the run fails.");
}

// pybind11 ignores a second __init__ on a built object (it cannot rebuild a C++ object in place):
// World.__init__ called again raises instead of returning None and changing nothing.
void guard_world_init(py::module_& m) {
  py::object cls = m.attr("World");
  py::object init = cls.attr("__init__");
  static const std::string doc = py::str(init.attr("__doc__"));  // pybind11 keeps the pointer
  cls.attr("__init__") = py::cpp_function(
      [init](py::handle self, py::args args, py::kwargs kw) {
        auto* inst = reinterpret_cast<py::detail::instance*>(self.ptr());
        if (inst->get_value_and_holder().holder_constructed())
          throw py::type_error("World.__init__: this World is built already; make a new World(scene)");
        init(self, *args, **kw);
      },
      py::name("checked_init"), py::is_method(cls), py::doc(doc.c_str()));  // named __init__, pybind11 would skip it
}

}  // namespace

PYBIND11_MODULE(softcontact, m) {
#ifdef SOFTCONTACT_HAVE_TETGEN
  sim::copyleft::register_tetgen();  // scenes that mesh a surface file, as the CLI
#endif
  m.doc() =
      "softcontact: collision response between deformable tissues (stages 1-4 of the paper), "
      "scene files, off-screen rendering.\n\n"
      "Every array returned is a NumPy copy the caller owns. World.step releases the GIL.";
  m.attr("__version__") = app::version();
  py::register_exception<sim::InputError>(m, "SceneError", PyExc_ValueError);
  py::register_exception<sim::NumericalError>(m, "NumericalError", PyExc_RuntimeError);
  py::register_exception<app::OutputError>(m, "OutputError", PyExc_OSError);
  py::register_exception<softcontact_py::Cancelled>(m, "Cancelled", PyExc_RuntimeError);
  softcontact_py::set_main_thread(py::module_::import("threading").attr("main_thread")().attr("ident").cast<unsigned long>());

  bind_scene(m);
  bind_probe_path(m);
  bind_world(m);
  bind_render_and_run(m);
  guard_world_init(m);

  // Stepping threads stop, and the renderer's thread and GL context go, before the interpreter does.
  py::module_::import("atexit").attr("register")(py::cpp_function([] {
    softcontact_py::stop_all_steps();
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lk(g_render_m);
    g_render.reset();
  }));
}
