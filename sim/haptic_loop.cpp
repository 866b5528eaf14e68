#include "sim/haptic_loop.hpp"

#include <cmath>

namespace sim {

HapticLoop::HapticLoop(std::unique_ptr<World> shadow, double rate_hz, Clock::time_point origin, double t0)
    : shadow_(std::move(shadow)), rate_(rate_hz), t0_(t0), origin_(origin), th_([this] { run(); }) {}

HapticLoop::~HapticLoop() {
  {
    std::lock_guard<std::mutex> lk(m_);
    stop_ = true;
  }
  cv_.notify_all();
  if (th_.joinable()) th_.join();
}

void HapticLoop::publish(const World& w) {
  std::lock_guard<std::mutex> lk(m_);
  const auto& bodies = w.bodies();
  x_.resize(bodies.size());
  v_.resize(bodies.size());
  for (size_t i = 0; i < bodies.size(); ++i) {
    x_[i] = bodies[i]->state.x;  // same sizes after the first: no allocation
    v_[i] = bodies[i]->state.v;
  }
  state_t_ = w.time();
  ++published_;
}

std::vector<HapticLoop::Tick> HapticLoop::finish(double t_end) {
  {
    std::lock_guard<std::mutex> lk(m_);
    end_t_ = t_end;
  }
  cv_.notify_all();
  th_.join();
  if (error_) std::rethrow_exception(error_);
  // A run slower than real time ends after the wall clock passed t_end: the ticks made after it
  // belong to no step of the run.
  while (!ticks_.empty() && ticks_.back().t > t_end + 1e-9 / rate_) ticks_.pop_back();
  return std::move(ticks_);
}

void HapticLoop::run() {
  long long seen = 0;
  double state_t = 0;
  // The first tick after t0 (tick times k / rate, as the offline haptic mode has them).
  for (long long k = static_cast<long long>(std::floor(t0_ * rate_ + 1e-9)) + 1;; ++k) {
    const double t = static_cast<double>(k) / rate_;
    const Clock::time_point due =
        origin_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t - t0_));
    {
      std::unique_lock<std::mutex> lk(m_);
      // Sleep until the tick is due, or the run ends before it.
      cv_.wait_until(lk, due, [&] { return stop_ || (end_t_ >= 0 && t > end_t_ + 1e-9 / rate_); });
      if (stop_ || (end_t_ >= 0 && t > end_t_ + 1e-9 / rate_)) return;
      if (published_ != seen) {  // the latest step's state into the shadow world
        for (size_t i = 0; i < x_.size(); ++i) {
          Body& b = shadow_->body(static_cast<int>(i));
          b.state.x = x_[i];
          b.state.v = v_[i];
        }
        seen = published_;
        state_t = state_t_;
      }
    }
    Tick tk;
    tk.t = t;
    tk.late_ms = std::max(0.0, ms_between(due));
    tk.state_t = state_t;
    try {
      tk.sample = shadow_->probe_feedback(t);
    } catch (...) {
      error_ = std::current_exception();
      return;
    }
    ticks_.push_back(tk);
  }
}

}  // namespace sim
