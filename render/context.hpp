// Off-screen GL contexts behind one small interface: OSMesa (4.5 core, the default on Debian 12)
// and EGL surfaceless (EGL_MESA_platform_surfaceless, for Mesa >= 25.1 and GPU hosts).
// In: a backend name. Out: a current 4.5 core context with gl:: loaded, or a one-line error.
#pragma once
#include <memory>
#include <string>

namespace render {

class GlContext {
 public:
  virtual ~GlContext() = default;
  virtual const char* backend() const = 0;
  virtual void make_current() = 0;
};

// backend: "osmesa" | "egl". Throws std::runtime_error with a clear one-line message if the
// backend is missing or cannot give a 4.5 core context.
std::unique_ptr<GlContext> create_context(const std::string& backend);
bool backend_compiled(const std::string& backend);

}  // namespace render
