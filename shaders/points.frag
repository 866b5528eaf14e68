#version 450 core
// Screen-space disc with a dark outline: shaded as a small sphere in front of the surfaces, flat
// (and drawn smaller) where it lies behind one.
uniform vec3 u_color;
uniform int u_hidden;
out vec4 o_color;
void main() {
  vec2 c = gl_PointCoord * 2.0 - 1.0;
  float r2 = dot(c, c);
  if (r2 > 1.0) discard;
  if (r2 > 0.62) {  // the outline ring: the point reads on any tissue colour
    o_color = vec4(0.06, 0.06, 0.08, 1.0);
    return;
  }
  if (u_hidden != 0) {
    o_color = vec4(u_color, 1.0);
    return;
  }
  vec3 n = vec3(c.x, -c.y, sqrt(1.0 - r2));
  float d = max(dot(n, normalize(vec3(0.4, 0.5, 0.8))), 0.0);
  vec3 col = u_color * (0.55 + 0.45 * d) + vec3(0.30 * pow(d, 24.0));
  o_color = vec4(clamp(col, 0.0, 1.0), 1.0);
}
