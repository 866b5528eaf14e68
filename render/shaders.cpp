#include "shaders.hpp"

#include <stdexcept>
#include <string>

namespace render {
namespace {

GLuint compile(GLenum type, const char* name) {
  const char* src = shader_source(name);
  if (!src) throw std::runtime_error(std::string("render: shader ") + name + " not embedded");
  GLuint s = gl::CreateShader(type);
  gl::ShaderSource(s, 1, &src, nullptr);
  gl::CompileShader(s);
  GLint ok = 0;
  gl::GetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    gl::GetShaderInfoLog(s, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("render: shader ") + name + " failed to compile: " + log);
  }
  return s;
}
}  // namespace

GLuint program(const char* vs, const char* fs) {
  GLuint v = compile(GL_VERTEX_SHADER, vs), f = compile(GL_FRAGMENT_SHADER, fs);
  GLuint p = gl::CreateProgram();
  gl::AttachShader(p, v);
  gl::AttachShader(p, f);
  gl::LinkProgram(p);
  gl::DeleteShader(v);
  gl::DeleteShader(f);
  GLint ok = 0;
  gl::GetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    gl::GetProgramInfoLog(p, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("render: program ") + vs + " failed to link: " + log);
  }
  return p;
}
}  // namespace render
