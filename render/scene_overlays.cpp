#include "scene_overlays.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace render {

Mat4 view_matrix(const Camera& cam) {
  return look_at(cam.position.cast<float>(), cam.target.cast<float>(), cam.up.cast<float>());
}

Mat4 projection_matrix(const Camera& cam, const sim::FrameSnapshot& f, int vw, int vh) {
  const sim::Aabb box = snapshot_bounds(f);
  const sim::Vec3 eye = cam.position;
  double far_d = 1.0, near_d = 1e-3;
  if (!box.empty()) {
    const sim::Vec3 c = 0.5 * (box.lo + box.hi);
    const double r = 0.5 * (box.hi - box.lo).norm();
    const double d = (c - eye).norm();
    far_d = d + 2 * r + 1e-3;
    near_d = std::max(d - 2 * r, far_d * 1e-3);
  }
  return perspective(float(cam.fov_deg * M_PI / 180.0), float(vw) / float(vh), float(near_d), float(far_d));
}

void draw_lines(GLuint line_prog, GLuint vao, GLuint vbo, const sim::FrameSnapshot& f, const RenderOptions& o,
                const Mat4& vp) {
  std::vector<float> lines;
  auto add_line = [&](const sim::Vec3& a, const sim::Vec3& b, const std::array<float, 4>& c) {
    lines.insert(lines.end(), {float(a.x()), float(a.y()), float(a.z()), c[0], c[1], c[2], c[3], float(b.x()),
                               float(b.y()), float(b.z()), c[0], c[1], c[2], c[3]});
  };
  for (const auto& b : f.bodies) {
    if (o.wireframe)
      for (int t = 0; t < b.faces->rows(); ++t)
        for (int k = 0; k < 3; ++k) {
          int u = (*b.faces)(t, k), v = (*b.faces)(t, (k + 1) % 3);
          if (u < v) add_line(sim::row3(b.x, u), sim::row3(b.x, v), {0.1f, 0.1f, 0.1f, 0.35f});
        }
    if (o.force_arrows)
      for (int i = 0; i < b.force.rows(); ++i) {
        sim::Vec3 F = sim::row3(b.force, i);
        if (F.squaredNorm() > 0)
          add_line(sim::row3(b.x, i), sim::row3(b.x, i) + o.force_arrow_scale * F, {0.05f, 0.05f, 0.05f, 1.0f});
      }
  }
  if (!lines.empty()) {
    gl::Enable(GL_BLEND);
    gl::BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    gl::UseProgram(line_prog);
    set_mat(line_prog, "u_mvp", vp);
    gl::Uniform1f(gl::GetUniformLocation(line_prog, "u_depth_bias"), 1e-4f);
    gl::BindVertexArray(vao);
    gl::BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl::BufferData(GL_ARRAY_BUFFER, lines.size() * sizeof(float), lines.data(), GL_STREAM_DRAW);
    float_attribs(3, 4);
    gl::DrawArrays(GL_LINES, 0, static_cast<GLsizei>(lines.size() / 7));
    gl::Disable(GL_BLEND);
    gl::check("line pass");
  }
}

void draw_points(GLuint point_prog, GLuint vao, GLuint vbo, const sim::FrameSnapshot& f, const RenderOptions& o,
                 const Mat4& vp, std::vector<float>& scratch) {
  // Points: blue stage-4, green border, red colliding on top. First every point, with the depth
  // test off, smaller and outlined (those behind a surface read as behind, but show); then the
  // ones in front, at full size over them.
  gl::UseProgram(point_prog);
  set_mat(point_prog, "u_mvp", vp);
  gl::Uniform1f(gl::GetUniformLocation(point_prog, "u_depth_bias"), 2e-3f);
  gl::Enable(GL_PROGRAM_POINT_SIZE);
  gl::BindVertexArray(vao);
  auto draw_set = [&](const sim::BodySnapshot& b, const std::vector<int>& set, const Rgb& c) {
    if (set.empty()) return;
    scratch.resize(set.size() * 3);
    for (size_t k = 0; k < set.size(); ++k)
      for (int d = 0; d < 3; ++d) scratch[k * 3 + d] = float(b.x(set[k], d));
    gl::BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl::BufferData(GL_ARRAY_BUFFER, scratch.size() * sizeof(float), scratch.data(), GL_STREAM_DRAW);
    float_attribs(3, 0);
    set_rgb(point_prog, "u_color", c);
    gl::DrawArrays(GL_POINTS, 0, static_cast<GLsizei>(set.size()));
  };
  for (int hidden = o.show_hidden_points ? 1 : 0; hidden >= 0; --hidden) {
    if (hidden) gl::Disable(GL_DEPTH_TEST);
    // Colliding points a quarter larger: the fewest, and the ones the figures are about.
    auto size = [&](double k) {
      gl::Uniform1f(gl::GetUniformLocation(point_prog, "u_size"), float(o.point_size * k * (hidden ? 0.8 : 1.0)));
    };
    gl::Uniform1i(gl::GetUniformLocation(point_prog, "u_hidden"), hidden);
    size(1.0);
    for (const auto& b : f.bodies)
      if (o.show_stage4) draw_set(b, b.stage4, o.stage4_color);
    for (const auto& b : f.bodies)
      if (o.show_border) draw_set(b, b.border, o.border_color);
    size(1.25);
    for (const auto& b : f.bodies)
      if (o.show_colliding) draw_set(b, b.colliding, o.colliding_color);
    gl::Enable(GL_DEPTH_TEST);
  }
  gl::Disable(GL_PROGRAM_POINT_SIZE);
  gl::check("point pass");
}

}  // namespace render
