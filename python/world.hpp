// softcontact.World: a sim::World built from a Scene, stepped with the GIL released, its state
// read as NumPy copies. One mutex orders step() against every reader, so a Python thread may read
// or render while another steps; the probe's next position has a lock of its own, so a device
// thread can set it at any time (it takes effect at the next step). Rule kept throughout: nothing
// waits for the world's mutex while holding the GIL.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <atomic>
#include <mutex>
#include <optional>
#include <stdexcept>

#include "python/arrays.hpp"
#include "python/scene.hpp"
#include "render/force_history.hpp"
#include "sim/snapshot.hpp"

namespace softcontact_py {

namespace py = pybind11;

// step() stopped by World.cancel() or by the interpreter's exit (softcontact.Cancelled).
struct Cancelled : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The interpreter is leaving (atexit): every running step() stops after its current step, and
// this returns once none runs, so no stepping thread takes the GIL while the interpreter goes.
void stop_all_steps();
// The main thread's ident (threading.main_thread().ident): only there are signals checked.
void set_main_thread(unsigned long ident);

class PyWorld {
 public:
  PyWorld(const PyScene& scene, const std::optional<std::string>& method);

  py::dict step(py::handle n);
  // Stops a running step() after its current step (it raises Cancelled); with none running, the
  // next step() raises at once. Callable from any thread, without waiting.
  void cancel() { cancel_.store(true); }
  double t() const;
  int steps() const;
  double dt() const { return scene_->world.dt; }
  std::string method() const { return method_; }
  const PyScene& scene() const { return src_; }
  std::vector<std::string> body_names() const;
  uint64_t state_hash() const;

  // Per body (an index or a name).
  py::array_t<double> vertices(py::handle body) const;
  py::array_t<double> rest_vertices(py::handle body) const;
  py::array_t<int32_t> tets(py::handle body) const;
  py::array_t<int32_t> faces(py::handle body) const;
  py::array_t<int32_t> colliding(py::handle body) const;
  py::array_t<int32_t> border(py::handle body) const;
  py::array_t<int32_t> stage4(py::handle body) const;
  py::array_t<double> depths(py::handle body) const;
  py::array_t<double> response_forces(py::handle body) const;

  py::array_t<double> feedback_force() const;
  py::dict report() const;
  py::dict stage_times() const;

  bool has_probe() const { return world_.has_probe(); }
  double probe_radius() const;
  py::array_t<double> probe_position() const;
  void set_probe(py::handle position, py::handle velocity);
  void set_probe_path(py::handle keys, const std::string& interp, bool loop);
  sim::ProbePath probe_path() const;

  // What render() draws: the latest state, the HUD's force history.
  std::pair<sim::FrameSnapshot, render::HudInfo> frame() const;

  // The last finished step's time and feedback force on the probe, without waiting for a running
  // step: a device thread's read at its own rate.
  std::pair<double, py::array_t<double>> feedback() const;

 private:
  std::unique_lock<std::mutex> lock() const;  // the world's mutex, waited for without the GIL
  int body_index(py::handle body) const;
  // A copy of one of a body's last-step contact lists, read under the world's lock.
  template <class T>
  py::array_t<T> contact_copy(py::handle body, std::vector<T> sim::BodyContact::*list) const {
    const int i = body_index(body);
    auto lk = lock();
    return copy_vector(world_.contact(i).*list);
  }
  void require_probe(const char* what) const;
  void apply_drive();  // under the world's mutex, before a step

  PyScene src_;
  std::shared_ptr<const sim::Scene> scene_;
  std::string method_;
  sim::World world_;
  render::ForceHistory history_;
  sim::StepReport last_;
  std::string failed_;  // the message of the NumericalError that stopped this world
  mutable std::mutex m_;
  std::mutex drive_m_;
  mutable std::mutex feedback_m_;  // guards the two below, published after every step
  double feedback_t_ = 0;
  sim::Vec3 feedback_f_ = sim::Vec3::Zero();
  struct Drive {
    sim::Vec3 p;
    std::optional<sim::Vec3> v;
  };
  std::optional<Drive> drive_;
  std::atomic<bool> cancel_{false};
};

}  // namespace softcontact_py
