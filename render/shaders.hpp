// GL programs from the shaders embedded at build time (shaders/ → shaders_embedded.cpp).
#pragma once
#include "gl.hpp"

namespace render {

const char* shader_source(const char* name);  // the embedded text of shaders/<name>; null if absent
// The linked program of two embedded shaders; throws std::runtime_error with the GL log.
GLuint program(const char* vs, const char* fs);

}  // namespace render
