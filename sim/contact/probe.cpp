#include "sim/contact/probe.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

#include "sim/base/read_file.hpp"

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

std::vector<Keyframe> read_path_csv(const std::string& path) {
  std::string text = read_text_file(path, size_t(1) << 28);
  std::vector<Keyframe> keys;
  std::istringstream in(text);
  std::string line;
  int ln = 0;
  while (std::getline(in, line)) {
    ++ln;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    double v[4];
    size_t pos = 0;
    bool ok = true;
    for (int k = 0; k < 4 && ok; ++k) {
      while (pos < line.size() && line[pos] == ' ') ++pos;
      auto r = std::from_chars(line.data() + pos, line.data() + line.size(), v[k]);
      if (r.ec != std::errc() || !std::isfinite(v[k])) {
        ok = false;
        break;
      }
      pos = static_cast<size_t>(r.ptr - line.data());
      while (pos < line.size() && line[pos] == ' ') ++pos;
      if (k < 3) {
        if (pos >= line.size() || line[pos] != ',') {
          ok = false;
          break;
        }
        ++pos;
      } else if (pos != line.size()) {
        ok = false;
      }
    }
    if (!ok) {
      if (keys.empty() && ln == 1 && line.find('t') != std::string::npos) continue;  // header
      throw InputError(path + ":" + std::to_string(ln) + ": expected four finite numbers t,x,y,z");
    }
    if (!(std::max({std::abs(v[1]), std::abs(v[2]), std::abs(v[3])}) <= kMaxCoordinate))
      throw InputError(path + ":" + std::to_string(ln) + ": expected coordinates of magnitude <= 1e9 m");
    keys.push_back({v[0], Vec3(v[1], v[2], v[3])});
  }
  if (keys.empty()) throw InputError(path + ":1: expected at least one row t,x,y,z");
  return keys;
}

}  // namespace sim
