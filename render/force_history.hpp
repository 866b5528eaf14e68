// The HUD's force plot: |F| of the probe over the last seconds of steps, and the HudInfo a panel
// draws from it. Header-only (no GL), so `run` keeps one per method in builds without a renderer,
// and the Python module one per world: both draw the same plot from the same steps.
#pragma once
#include <algorithm>
#include <cmath>
#include <deque>
#include <string>
#include <utility>

#include "render/renderer.hpp"

namespace render {

class ForceHistory {
 public:
  // dt: the step (s); the window holds round(seconds / dt) steps, at least one.
  explicit ForceHistory(double dt, double seconds = 2.0)
      : len_(static_cast<size_t>(std::max(1.0, std::round(seconds / dt)))), dt_(dt) {}
  void push(double f_mag) {
    h_.push_back(static_cast<float>(f_mag));
    if (h_.size() > len_) h_.pop_front();
  }
  // At most ~300 plot samples: the max over each bucket keeps the spikes visible.
  HudInfo hud(std::string scene, std::string method) const {
    HudInfo info;
    info.scene = std::move(scene);
    info.method = std::move(method);
    info.history_seconds = static_cast<double>(len_) * dt_;
    info.history_filled = static_cast<double>(h_.size()) / static_cast<double>(len_);
    const size_t bucket = std::max<size_t>(1, (h_.size() + 299) / 300);
    for (size_t a = 0; a < h_.size(); a += bucket) {
      float m = 0;
      for (size_t b = a; b < std::min(h_.size(), a + bucket); ++b) m = std::max(m, h_[b]);
      info.force_history.push_back(m);
    }
    return info;
  }

 private:
  size_t len_;
  double dt_;
  std::deque<float> h_;
};

}  // namespace render
