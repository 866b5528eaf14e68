#include "sim/contact/probe.hpp"

#include <charconv>
#include <cmath>
#include <sstream>


namespace sim {

ProbePath::ProbePath(std::vector<Keyframe> keys, Interp interp, bool loop)
    : keys_(std::move(keys)), interp_(interp), loop_(loop) {
  if (keys_.empty()) throw InputError("probe path: expected at least one keyframe");
  for (size_t i = 0; i < keys_.size(); ++i) {
    if (!std::isfinite(keys_[i].t) || !keys_[i].p.allFinite())
      throw InputError("probe path: keyframe " + std::to_string(i) + ": expected finite time and position");
    if (i && !(keys_[i].t > keys_[i - 1].t))
      throw InputError("probe path: keyframe " + std::to_string(i) + ": expected a time greater than the previous one");
  }
  if (loop_ && keys_.size() < 2) throw InputError("probe path: a looping path needs at least two keyframes");
}

void ProbePath::locate(double t, int& seg, double& u, double& dts, bool& outside) const {
  const int n = static_cast<int>(keys_.size());
  outside = false;
  if (n == 1) {
    seg = 0;
    u = 0;
    dts = 1;
    outside = true;
    return;
  }
  const double t0 = keys_.front().t, t1 = keys_.back().t;
  if (loop_) {
    double period = t1 - t0;
    t = t0 + std::fmod(std::fmod(t - t0, period) + period, period);
  } else if (t <= t0 || t >= t1) {
    seg = t <= t0 ? 0 : n - 2;
    u = t <= t0 ? 0.0 : 1.0;
    dts = keys_[seg + 1].t - keys_[seg].t;
    outside = true;
    return;
  }
  seg = 0;
  int lo = 0, hi = n - 1;  // binary search: keys_[lo].t <= t < keys_[hi].t
  while (hi - lo > 1) {
    int mid = (lo + hi) / 2;
    (keys_[mid].t <= t ? lo : hi) = mid;
  }
  seg = lo;
  dts = keys_[seg + 1].t - keys_[seg].t;
  u = (t - keys_[seg].t) / dts;
}

Vec3 ProbePath::key(int i) const {
  const int n = static_cast<int>(keys_.size());
  if (loop_) {
    // The last key closes the loop onto the first: indices wrap over n−1 distinct points.
    const int m = n - 1;
    return keys_[((i % m) + m) % m].p;
  }
  if (i < 0) return 2 * keys_[0].p - keys_[1].p;  // reflected end tangents
  if (i >= n) return 2 * keys_[n - 1].p - keys_[n - 2].p;
  return keys_[i].p;
}

Vec3 ProbePath::position(double t) const {
  int s;
  double u, dts;
  bool outside;
  locate(t, s, u, dts, outside);
  if (keys_.size() == 1) return keys_[0].p;
  if (interp_ == Interp::Linear) return (1 - u) * keys_[s].p + u * keys_[s + 1].p;
  const Vec3 p0 = key(s - 1), p1 = key(s), p2 = key(s + 1), p3 = key(s + 2);
  const double u2 = u * u, u3 = u2 * u;
  return 0.5 * ((2 * p1) + (-p0 + p2) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u2 + (-p0 + 3 * p1 - 3 * p2 + p3) * u3);
}

Vec3 ProbePath::velocity(double t) const {
  int s;
  double u, dts;
  bool outside;
  locate(t, s, u, dts, outside);
  if (outside) return Vec3::Zero();
  if (interp_ == Interp::Linear) return (keys_[s + 1].p - keys_[s].p) / dts;
  const Vec3 p0 = key(s - 1), p1 = key(s), p2 = key(s + 1), p3 = key(s + 2);
  const Vec3 dpdu =
      0.5 * ((-p0 + p2) + 2 * (2 * p0 - 5 * p1 + 4 * p2 - p3) * u + 3 * (-p0 + 3 * p1 - 3 * p2 + p3) * u * u);
  return dpdu / dts;
}


}  // namespace sim
