// The probe: a rigid, kinematic sphere moved along a scripted path.
// In: keyframes {t (s), position (m)}, linear or Catmull–Rom interpolation, optional looping.
// Out: position and exact velocity (the analytic derivative of the interpolant) at any time t.
// Invariants: keyframe times strictly increase; before the first / after the last key the probe
// rests at the end key (velocity 0) unless the path loops.
#pragma once
#include <string>

#include "sim/base/types.hpp"

namespace sim {

struct Keyframe {
  double t;
  Vec3 p;
};

enum class Interp { Linear, CatmullRom };

class ProbePath {
 public:
  ProbePath() = default;
  ProbePath(std::vector<Keyframe> keys, Interp interp, bool loop);  // throws InputError
  Vec3 position(double t) const;
  Vec3 velocity(double t) const;
  const std::vector<Keyframe>& keys() const { return keys_; }
  Interp interp() const { return interp_; }
  bool loop() const { return loop_; }

 private:
  // Segment index and local parameter u in [0,1] for time t (after looping).
  void locate(double t, int& seg, double& u, double& dt_seg, bool& outside) const;
  Vec3 key(int i) const;  // with end / loop handling for Catmull–Rom neighbours
  std::vector<Keyframe> keys_;
  Interp interp_ = Interp::Linear;
  bool loop_ = false;
};


struct Probe {
  double radius = 0.01;   // m
  double friction = 1.0;  // λ_j of eq. (2) for contacts with the probe
  ProbePath path;
};

}  // namespace sim
