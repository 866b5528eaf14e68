// Cameras: the view and projection matrices the passes use, and a camera that frames a snapshot.
#pragma once
#include <Eigen/Core>
#include <optional>

#include "sim/mesh/geometry.hpp"
#include "sim/snapshot.hpp"
#include "sim/view.hpp"

namespace render {

using Camera = sim::Camera;
using Mat4 = Eigen::Matrix4f;
using V3f = Eigen::Vector3f;

// Right-handed view matrix looking from eye at `at`.
Mat4 look_at(const V3f& eye, const V3f& at, const V3f& up);
// OpenGL perspective projection; fovy in radians, n and f the near and far planes.
Mat4 perspective(float fovy, float aspect, float n, float f);
// The box around every body and the probe of a snapshot.
sim::Aabb snapshot_bounds(const sim::FrameSnapshot& f);
// A camera that frames every body and the probe from `view_dir` (from the target toward the eye).
Camera frame_all(const sim::FrameSnapshot& f, double fov_deg, double aspect,
                 const sim::Vec3& view_dir = sim::Vec3(0.35, -1.0, 0.75), const sim::Vec3& up = sim::Vec3::UnitZ());

// The camera a run draws with: the scene's fixed one, else frame_all from the options' view_dir.
inline Camera scene_camera(const std::optional<Camera>& fixed, const sim::DrawOptions& o, const sim::FrameSnapshot& f,
                           double aspect) {
  return fixed ? *fixed : frame_all(f, 35, aspect, o.view_dir);
}

}  // namespace render
