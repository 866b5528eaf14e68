// The haptic loop on a thread of its own, for a run paced to the wall clock: it ticks at rate_hz,
// each tick the probe's feedback force (World::probe_feedback, stages 1–2 with the probe on its
// path) against the latest state the stepping thread published. The loop owns a second World
// built from the same scene (the same meshes, models, pairs and probe path) that holds that
// state, so a tick neither waits for a step nor reads what a step writes.
// Invariants: tick k is due at wall time origin + (k / rate − t0) s, k from the first after t0;
// each tick sees the state of one whole step (publish copies every body's x and v under a lock).
#pragma once
#include <atomic>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "sim/world.hpp"

namespace sim {

class HapticLoop {
 public:
  struct Tick {
    double t = 0;           // s, simulated time of the tick (k / rate)
    HapticSample sample;    // the force and its evaluation time
    double state_t = 0;     // s, the simulated time of the state it was evaluated against
    double late_ms = 0;     // how long after its due time the tick started
  };
  // shadow: a World of the same scene, not stepped; origin: when simulated time t0 is due.
  HapticLoop(std::unique_ptr<World> shadow, double rate_hz, Clock::time_point origin, double t0);
  ~HapticLoop();  // stops the thread (ticks not yet due are not made)
  HapticLoop(const HapticLoop&) = delete;
  HapticLoop& operator=(const HapticLoop&) = delete;
  // The stepping thread, after a step: the state the next ticks are evaluated against.
  void publish(const World& w);
  // Ticks up to t_end (waits for those due), stops the thread, returns every tick up to t_end in
  // order (a run slower than real time has ticked past it: those are dropped); a tick's
  // NumericalError is rethrown here.
  std::vector<Tick> finish(double t_end);

 private:
  void run();
  std::unique_ptr<World> shadow_;
  double rate_, t0_;
  Clock::time_point origin_;
  std::mutex m_;
  std::condition_variable cv_;
  std::vector<MatX3> x_, v_;  // the published state (under m_)
  double state_t_ = 0;        // its simulated time (under m_)
  long long published_ = 0;   // publications so far (under m_)
  double end_t_ = -1;         // finish(): the last tick's time (under m_; < 0: open-ended)
  bool stop_ = false;         // under m_
  std::vector<Tick> ticks_;   // the thread's until it is joined
  std::exception_ptr error_;
  std::thread th_;  // last: started once the members above exist
};

}  // namespace sim
