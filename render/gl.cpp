#include "gl.hpp"

#include <cstdio>
#include <stdexcept>

namespace gl {
#define SOFTCONTACT_GL_DEFINE(type, name) type name = nullptr;
SOFTCONTACT_GL_FUNCS(SOFTCONTACT_GL_DEFINE)
#undef SOFTCONTACT_GL_DEFINE

std::string load(ProcLoader loader) {
#define SOFTCONTACT_GL_LOAD(type, name)              \
  name = reinterpret_cast<type>(loader("gl" #name)); \
  if (!name) return "gl" #name;
  SOFTCONTACT_GL_FUNCS(SOFTCONTACT_GL_LOAD)
#undef SOFTCONTACT_GL_LOAD
  return "";
}

void check(const char* where) {
  GLenum e = GetError();
  if (e != GL_NO_ERROR) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "0x%04x", e);
    throw std::runtime_error(std::string("OpenGL error ") + buf + " after " + where);
  }
}
}  // namespace gl
