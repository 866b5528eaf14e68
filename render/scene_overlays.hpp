// The parts of a frame's scene drawn over the surfaces, and the camera's matrices: lines
// (wireframe, force arrows), the point sets (stage 4 blue, border green, colliding red on top)
// and the uniforms they share. Free functions over the renderer's GL objects (renderer.cpp).
#pragma once
#include <vector>

#include "camera.hpp"
#include "gl.hpp"
#include "renderer.hpp"

namespace render {

inline void set_mat(GLuint p, const char* name, const Mat4& m) {
  gl::UniformMatrix4fv(gl::GetUniformLocation(p, name), 1, GL_FALSE, m.data());
}
inline void set_rgb(GLuint p, const char* name, const Rgb& c) {
  gl::Uniform3f(gl::GetUniformLocation(p, name), c[0], c[1], c[2]);
}

// Float vertex attributes of the bound array buffer: attribute 0 with n0 floats at offset 0,
// attribute 1 with n1 floats after them (n1 = 0: attribute 1 off).
inline void float_attribs(int n0, int n1) {
  const GLsizei stride = static_cast<GLsizei>((n0 + n1) * sizeof(float));
  gl::EnableVertexAttribArray(0);
  gl::VertexAttribPointer(0, n0, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(0));
  if (n1 == 0) {
    gl::DisableVertexAttribArray(1);
    return;
  }
  gl::EnableVertexAttribArray(1);
  gl::VertexAttribPointer(1, n1, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(n0 * sizeof(float)));
}

Mat4 view_matrix(const Camera& cam);
// The perspective with near and far planes from the scene's extent around the camera.
Mat4 projection_matrix(const Camera& cam, const sim::FrameSnapshot& f, int vw, int vh);
// Wireframe and force arrows, blended, with the line program through vao/vbo.
void draw_lines(GLuint line_prog, GLuint vao, GLuint vbo, const sim::FrameSnapshot& f, const RenderOptions& o,
                const Mat4& vp);
// The point sets: first every point with the depth test off, smaller and outlined (those behind a
// surface read as behind, but show); then the ones in front, at full size over them.
void draw_points(GLuint point_prog, GLuint vao, GLuint vbo, const sim::FrameSnapshot& f, const RenderOptions& o,
                 const Mat4& vp, std::vector<float>& scratch);

}  // namespace render
