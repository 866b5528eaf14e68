#version 450 core
layout(location = 0) in vec3 a_pos;
uniform mat4 u_mvp;
uniform float u_size;
uniform float u_depth_bias;
void main() {
  gl_Position = u_mvp * vec4(a_pos, 1.0);
  gl_Position.z -= u_depth_bias * gl_Position.w;  // surface points win against their own faces
  gl_PointSize = u_size;
}
