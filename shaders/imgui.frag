#version 450 core
in vec2 v_uv;
in vec4 v_color;
uniform sampler2D u_tex;
out vec4 o_color;
void main() { o_color = v_color * texture(u_tex, v_uv); }
