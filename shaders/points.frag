#version 450 core
// Screen-space disc shaded as a small sphere.
uniform vec3 u_color;
out vec4 o_color;
void main() {
  vec2 c = gl_PointCoord * 2.0 - 1.0;
  float r2 = dot(c, c);
  if (r2 > 1.0) discard;
  vec3 n = vec3(c.x, -c.y, sqrt(1.0 - r2));
  float d = max(dot(n, normalize(vec3(0.4, 0.5, 0.8))), 0.0);
  vec3 col = u_color * (0.35 + 0.65 * d) + vec3(0.35 * pow(d, 24.0));
  o_color = vec4(clamp(col, 0.0, 1.0), 1.0);
}
