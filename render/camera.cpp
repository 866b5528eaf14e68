#include "camera.hpp"

#include <algorithm>
#include <cmath>

#include "sim/mesh/geometry.hpp"

namespace render {

Mat4 look_at(const V3f& eye, const V3f& at, const V3f& up) {
  V3f f = (at - eye).normalized();
  V3f s = f.cross(up).normalized();
  V3f u = s.cross(f);
  Mat4 m = Mat4::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m;
}
Mat4 perspective(float fovy, float aspect, float n, float f) {
  float t = std::tan(fovy / 2);
  Mat4 m = Mat4::Zero();
  m(0, 0) = 1 / (aspect * t);
  m(1, 1) = 1 / t;
  m(2, 2) = -(f + n) / (f - n);
  m(2, 3) = -2 * f * n / (f - n);
  m(3, 2) = -1;
  return m;
}

sim::Aabb snapshot_bounds(const sim::FrameSnapshot& f) {
  sim::Aabb box;
  for (auto& b : f.bodies)
    for (int i = 0; i < b.x.rows(); ++i) box.add(sim::row3(b.x, i));
  if (f.has_probe) {
    box.add(f.probe_center.array() - f.probe_radius);
    box.add(f.probe_center.array() + f.probe_radius);
  }
  return box;
}

Camera frame_all(const sim::FrameSnapshot& f, double fov_deg, double aspect, const sim::Vec3& view_dir,
                 const sim::Vec3& up) {
  const sim::Aabb box = snapshot_bounds(f);
  Camera c;
  c.fov_deg = fov_deg;
  c.up = up;
  if (box.empty()) return c;
  c.target = 0.5 * (box.lo + box.hi);
  const double radius = std::max(0.5 * (box.hi - box.lo).norm(), 1e-6);
  const double half = 0.5 * fov_deg * M_PI / 180.0;
  const double fit = std::min(std::tan(half), std::tan(half) * aspect);
  const double dist = radius / std::sin(std::atan(fit)) * 1.02;
  c.position = c.target + dist * view_dir.normalized();
  return c;
}

}  // namespace render
