#version 450 core
// Blinn–Phong, two-sided (inverted tets show their back faces shaded, not black).
in vec3 v_pos;
in vec3 v_nrm;
uniform vec3 u_color;
uniform vec3 u_eye;
uniform vec3 u_key_dir;
uniform vec3 u_fill_dir;
uniform float u_shininess;
uniform float u_specular;
uniform float u_alpha;  // 1 opaque
out vec4 o_color;
void main() {
  vec3 n = normalize(v_nrm);
  vec3 v = normalize(u_eye - v_pos);
  if (dot(n, v) < 0.0) n = -n;
  vec3 l = normalize(u_key_dir);
  vec3 h = normalize(l + v);
  float key = max(dot(n, l), 0.0);
  float fill = max(dot(n, normalize(u_fill_dir)), 0.0);
  float spec = pow(max(dot(n, h), 0.0), u_shininess) * u_specular;
  vec3 c = u_color * (0.18 + 0.70 * key + 0.22 * fill) + vec3(spec);
  o_color = vec4(pow(clamp(c, 0.0, 1.0), vec3(1.0 / 1.1)), u_alpha);
}
