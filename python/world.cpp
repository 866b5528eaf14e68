#include "sim/io/path_csv.hpp"
#include "python/world.hpp"

#include <chrono>
#include <climits>
#include <condition_variable>

#include "python/arrays.hpp"

namespace softcontact_py {

namespace {

// Steps running now (in step()'s loop, the GIL released), and whether the interpreter is leaving.
std::mutex g_steps_m;
std::condition_variable g_steps_cv;
int g_steps_running = 0;
std::atomic<bool> g_exiting{false};
std::atomic<unsigned long> g_main_ident{0};

// Counts a step loop from its start to its end (taken and dropped without the GIL).
struct RunningSteps {
  RunningSteps() {
    std::lock_guard<std::mutex> lk(g_steps_m);
    ++g_steps_running;
  }
  ~RunningSteps() {
    {
      std::lock_guard<std::mutex> lk(g_steps_m);
      --g_steps_running;
    }
    g_steps_cv.notify_all();
  }
  RunningSteps(const RunningSteps&) = delete;
  RunningSteps& operator=(const RunningSteps&) = delete;
};

// n as a count of steps: a Python int in [1, the steps this world can still count].
long long steps_arg(py::handle n, long long done) {
  const long long most = INT_MAX - done;  // the world counts its steps in an int
  if (!py::isinstance<py::int_>(n) || py::isinstance<py::bool_>(n))
    throw py::type_error("n: expected an int (a number of steps), got a " +
                         std::string(py::str(n.get_type().attr("__name__"))));
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(n.ptr(), &overflow);
  if (overflow == 0 && v == -1 && PyErr_Occurred()) throw py::error_already_set();
  if (overflow != 0 || v < 1 || v > most)
    throw py::value_error("n: expected 1 ... " + std::to_string(most) + " steps (a world counts at most " +
                          std::to_string(INT_MAX) + "; it has done " + std::to_string(done) + "), got " +
                          std::string(py::str(n)));
  return v;
}

std::optional<sim::Method> method_arg(const std::optional<std::string>& m) {
  if (!m) return std::nullopt;
  try {
    return sim::parse_method(*m);
  } catch (const sim::InputError& e) { throw py::value_error(e.what()); }  // it names "method:"
}

py::dict times_dict(const sim::StageTimes& s) {
  py::dict d;
#define SOFTCONTACT_PY_TIME(name) d[#name] = s.name;
  SOFTCONTACT_STAGE_TIMES(SOFTCONTACT_PY_TIME)
#undef SOFTCONTACT_PY_TIME
  d["total"] = s.total();
  d["rotate"] = s.model.rotate, d["assemble"] = s.model.assemble, d["solve"] = s.model.solve;  // integrate's phases
  return d;
}

// Every field of the report's list (sim/step_report.hpp), as forces.csv and run.json carry them.
py::dict report_dict(const sim::StepReport& rep) {
  py::dict d;
  d["t"] = rep.t, d["step"] = rep.step, d["probe_force"] = vec3_array(rep.probe_force);
#define SOFTCONTACT_PY_FIELD(type, name, summary, doc) d[#name] = rep.name;
  SOFTCONTACT_STEP_FIELDS(SOFTCONTACT_PY_FIELD)
#undef SOFTCONTACT_PY_FIELD
  d["ms"] = times_dict(rep.ms);
  d["wall_ms"] = rep.wall_ms;  // the step's wall time; its deadline in real time is dt
  return d;
}

}  // namespace

PyWorld::PyWorld(const PyScene& scene, const std::optional<std::string>& method)
    : src_(scene),
      scene_(scene.scene),
      method_(sim::method_name(method_arg(method).value_or(scene.scene->world.response.method))),
      world_(sim::build_world(*scene_, method_arg(method))),
      history_(scene_->world.dt) {}

std::unique_lock<std::mutex> PyWorld::lock() const {
  py::gil_scoped_release nogil;
  return std::unique_lock<std::mutex>(m_);
}

void set_main_thread(unsigned long ident) { g_main_ident.store(ident); }

void stop_all_steps() {
  g_exiting.store(true);
  py::gil_scoped_release nogil;  // a stepping thread may need the GIL to leave step()
  std::unique_lock<std::mutex> lk(g_steps_m);
  // A step is milliseconds; the bound only keeps a wedged thread from holding the exit forever.
  g_steps_cv.wait_for(lk, std::chrono::seconds(10), [] { return g_steps_running == 0; });
}

py::dict PyWorld::step(py::handle n_arg) {
  // Counted before the exit flag is read, both under the GIL: an exit either sees this call or
  // is seen by it. Destroyed after the GIL is back, so the exit waits for this thread to hold it.
  RunningSteps running;
  if (g_exiting.load()) throw Cancelled("step(): the interpreter is exiting");
  const long long n = steps_arg(n_arg, steps());
  // Signals reach Python on its main thread only: there Ctrl-C is checked, elsewhere cancel().
  const bool main_thread = PyThread_get_thread_ident() == g_main_ident.load();
  sim::StepReport rep;
  {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lk(m_);
    if (!failed_.empty())
      throw sim::NumericalError("this world stopped at t = " + std::to_string(world_.time()) +
                                " s and cannot step on: " + failed_);
    for (long long i = 0; i < n; ++i) {
      const bool exiting = g_exiting.load();
      if (exiting || cancel_.exchange(false))
        throw Cancelled("step(): cancelled after " + std::to_string(i) + " of " + std::to_string(n) +
                        " steps, at t = " + std::to_string(world_.time()) + " s" +
                        (exiting ? ": the interpreter is exiting" : " (the world can step on)"));
      apply_drive();
      try {
        last_ = world_.step();
      } catch (const sim::NumericalError& e) {
        failed_ = e.what();
        throw;
      }
      history_.push(last_.probe_force.norm());
      {
        std::lock_guard<std::mutex> fl(feedback_m_);
        feedback_t_ = last_.t, feedback_f_ = last_.probe_force;
      }
      if (main_thread && (i + 1) % 64 == 0 && i + 1 < n) {  // Ctrl-C between whole steps
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      }
    }
    rep = last_;
  }
  return report_dict(rep);
}

void PyWorld::apply_drive() {
  std::optional<Drive> d;
  {
    std::lock_guard<std::mutex> lk(drive_m_);
    d.swap(drive_);
  }
  if (!d) return;
  // Without a velocity: the backward difference from where the probe is now.
  const sim::Vec3 v = d->v ? *d->v : sim::Vec3((d->p - world_.probe_position()) / world_.config().dt);
  world_.drive_probe(d->p, v);
}

double PyWorld::t() const {
  auto lk = lock();
  return world_.time();
}
int PyWorld::steps() const {
  auto lk = lock();
  return world_.steps();
}
uint64_t PyWorld::state_hash() const {
  auto lk = lock();
  return world_.state_hash();
}

std::vector<std::string> PyWorld::body_names() const {
  std::vector<std::string> n;
  for (const auto& b : scene_->bodies) n.push_back(b.name);
  return n;
}

int PyWorld::body_index(py::handle body) const {
  const int n = static_cast<int>(scene_->bodies.size());
  if (py::isinstance<py::str>(body)) {
    const std::string name = body.cast<std::string>();
    for (int i = 0; i < n; ++i)
      if (scene_->bodies[i].name == name) return i;
    std::string names;
    for (const auto& b : scene_->bodies) names += (names.empty() ? "" : ", ") + b.name;
    throw py::value_error("body: no body named '" + name + "' (the scene's bodies: " + names + ")");
  }
  if (py::isinstance<py::int_>(body) && !py::isinstance<py::bool_>(body)) {
    const long long i = body.cast<long long>();
    if (i < 0 || i >= n)
      throw py::value_error("body: expected an index in [0, " + std::to_string(n) + "), got " + std::to_string(i));
    return static_cast<int>(i);
  }
  throw py::value_error("body: expected a body's index or name, got a " +
                        std::string(py::str(body.get_type().attr("__name__"))));
}

// Each reader copies under the world's lock, then builds its array with the GIL (held throughout).
py::array_t<double> PyWorld::vertices(py::handle body) const {
  const int i = body_index(body);
  auto lk = lock();
  return copy_rows(world_.bodies()[i]->state.x);
}
py::array_t<double> PyWorld::rest_vertices(py::handle body) const {
  return copy_rows(scene_->bodies[body_index(body)].mesh.V);
}
py::array_t<int32_t> PyWorld::tets(py::handle body) const { return copy_rows(scene_->bodies[body_index(body)].mesh.T); }
py::array_t<int32_t> PyWorld::faces(py::handle body) const {
  const int i = body_index(body);
  return copy_rows(*world_.bodies()[i]->faces);  // rest data: immutable after add_body
}
py::array_t<int32_t> PyWorld::colliding(py::handle body) const {
  return contact_copy(body, &sim::BodyContact::colliding);
}
py::array_t<int32_t> PyWorld::border(py::handle body) const { return contact_copy(body, &sim::BodyContact::border); }
py::array_t<int32_t> PyWorld::stage4(py::handle body) const { return contact_copy(body, &sim::BodyContact::stage4); }
py::array_t<double> PyWorld::depths(py::handle body) const { return contact_copy(body, &sim::BodyContact::depth); }
py::array_t<double> PyWorld::response_forces(py::handle body) const {
  const int i = body_index(body);
  auto lk = lock();
  const sim::Body& b = *world_.bodies()[i];
  const sim::MatX3& response = world_.contact(i).response;
  if (response.rows() != b.num_vertices()) {  // before the first contact: none
    py::array_t<double> z({static_cast<py::ssize_t>(b.num_vertices()), py::ssize_t(3)});
    std::fill(z.mutable_data(), z.mutable_data() + z.size(), 0.0);
    return z;
  }
  return copy_rows(response);
}

py::array_t<double> PyWorld::feedback_force() const {
  auto lk = lock();
  return vec3_array(last_.probe_force);
}
py::dict PyWorld::report() const {
  sim::StepReport r;
  {
    auto lk = lock();
    r = last_;
  }
  return report_dict(r);
}
py::dict PyWorld::stage_times() const {
  sim::StageTimes s;
  {
    auto lk = lock();
    s = last_.ms;
  }
  return times_dict(s);
}

void PyWorld::require_probe(const char* what) const {
  if (!world_.has_probe()) throw py::value_error(std::string(what) + ": the scene has no probe");
}
double PyWorld::probe_radius() const {
  require_probe("probe_radius");
  return world_.probe().radius;
}
py::array_t<double> PyWorld::probe_position() const {
  require_probe("probe_position");
  auto lk = lock();
  return vec3_array(world_.probe_position());
}

void PyWorld::set_probe(py::handle position, py::handle velocity) {
  require_probe("probe_position");
  Drive d{vec3_arg(position, "position"), std::nullopt};
  if (!velocity.is_none()) d.v = vec3_arg(velocity, "velocity");
  std::lock_guard<std::mutex> lk(drive_m_);  // never held long: no GIL concern
  drive_ = d;
}

void PyWorld::set_probe_path(py::handle keys, const std::string& interp, bool loop) {
  require_probe("set_probe_path");
  sim::Interp ip;
  if (interp == "linear") ip = sim::Interp::Linear;
  else if (interp == "catmull_rom") ip = sim::Interp::CatmullRom;
  else throw py::value_error("interp: expected \"linear\" or \"catmull_rom\", got \"" + interp + "\"");
  std::vector<sim::Keyframe> k;
  if (py::isinstance<py::str>(keys) || py::hasattr(keys, "__fspath__")) {
    const std::string path = py::str(py::module_::import("os").attr("fspath")(keys));
    try {
      k = sim::read_path_csv(path);
    } catch (const sim::InputError& e) { throw py::value_error(std::string("keys: ") + e.what()); }
  } else {
    auto a = real_array_arg(keys, 2, 4, "keys", "an array of shape (K, 4), rows t, x, y, z");
    for (py::ssize_t r = 0; r < a.shape(0); ++r)
      k.push_back({a.at(r, 0), sim::Vec3(a.at(r, 1), a.at(r, 2), a.at(r, 3))});
  }
  sim::Probe p = world_.probe();
  try {
    p.path = sim::ProbePath(std::move(k), ip, loop);
  } catch (const sim::InputError& e) { throw py::value_error(std::string("keys: ") + e.what()); }
  auto lk = lock();
  {
    std::lock_guard<std::mutex> dl(drive_m_);
    drive_.reset();
  }
  world_.set_probe(std::move(p));
}

std::pair<double, py::array_t<double>> PyWorld::feedback() const {
  require_probe("feedback");
  double t = 0;
  sim::Vec3 f;
  {
    std::lock_guard<std::mutex> fl(feedback_m_);  // held for a copy only: no GIL concern
    t = feedback_t_, f = feedback_f_;
  }
  return {t, vec3_array(f)};
}

sim::ProbePath PyWorld::probe_path() const {
  require_probe("probe_path");
  auto lk = lock();
  return world_.probe().path;
}

std::pair<sim::FrameSnapshot, render::HudInfo> PyWorld::frame() const {
  auto lk = lock();
  return {sim::make_snapshot(world_, last_), history_.hud(scene_->name, method_)};
}

}  // namespace softcontact_py
