#include "context.hpp"

#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "gl.hpp"

#ifdef SOFTCONTACT_HAVE_OSMESA
#include <GL/osmesa.h>
#endif
#ifdef SOFTCONTACT_HAVE_EGL
#include <EGL/egl.h>
#include <EGL/eglext.h>
#endif

namespace render {
namespace {

void load_or_throw(gl::ProcLoader loader, const char* backend) {
  std::string missing = gl::load(loader);
  if (!missing.empty()) throw std::runtime_error(std::string(backend) + ": OpenGL function " + missing + " is missing");
  gl::GetError();  // clear anything left by context creation
}

#ifdef SOFTCONTACT_HAVE_OSMESA
class OsMesaContext final : public GlContext {
 public:
  OsMesaContext() {
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           24,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           4,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           5,
                           0};
    ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!ctx_) throw std::runtime_error("osmesa: could not create a 4.5 core-profile context");
    make_current();
    load_or_throw([](const char* n) { return reinterpret_cast<void*>(OSMesaGetProcAddress(n)); }, "osmesa");
  }
  ~OsMesaContext() override { OSMesaDestroyContext(ctx_); }
  const char* backend() const override { return "osmesa"; }
  void make_current() override {
    // We render into our own framebuffer objects; the OSMesa buffer is a small placeholder.
    if (!OSMesaMakeCurrent(ctx_, buf_.data(), GL_UNSIGNED_BYTE, 16, 16))
      throw std::runtime_error("osmesa: OSMesaMakeCurrent failed");
  }

 private:
  OSMesaContext ctx_ = nullptr;
  std::vector<unsigned char> buf_ = std::vector<unsigned char>(16 * 16 * 4);
};
#endif

#ifdef SOFTCONTACT_HAVE_EGL
class EglContext final : public GlContext {
 public:
  EglContext() {
    auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_platform_display) throw std::runtime_error("egl: eglGetPlatformDisplayEXT is not available");
    dpy_ = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (dpy_ == EGL_NO_DISPLAY) throw std::runtime_error("egl: no surfaceless display (EGL_MESA_platform_surfaceless)");
    EGLint major = 0, minor = 0;
    if (!eglInitialize(dpy_, &major, &minor))
      throw std::runtime_error("egl: eglInitialize failed on the surfaceless platform");
    if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error("egl: desktop OpenGL is not available");
    // We render into our own FBO, so any config will do: surfaceless displays offer pbuffer
    // configs only (and with EGL_KHR_no_config_context none is needed at all).
    const EGLint cfg_attr[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig cfg = nullptr;
    EGLint n = 0;
    if (!eglChooseConfig(dpy_, cfg_attr, &cfg, 1, &n) || n < 1) {
      const char* ext = eglQueryString(dpy_, EGL_EXTENSIONS);
      if (!ext || !std::strstr(ext, "EGL_KHR_no_config_context"))
        throw std::runtime_error("egl: no OpenGL-renderable config on the surfaceless display");
      cfg = nullptr;  // EGL_NO_CONFIG_KHR
    }
    const EGLint ctx_attr[] = {
        EGL_CONTEXT_MAJOR_VERSION,           4,       EGL_CONTEXT_MINOR_VERSION, 5, EGL_CONTEXT_OPENGL_PROFILE_MASK,
        EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    ctx_ = eglCreateContext(dpy_, cfg, EGL_NO_CONTEXT, ctx_attr);
    if (ctx_ == EGL_NO_CONTEXT) throw std::runtime_error("egl: could not create a 4.5 core-profile context");
    make_current();
    load_or_throw([](const char* name) { return reinterpret_cast<void*>(eglGetProcAddress(name)); }, "egl");
  }
  ~EglContext() override {
    eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(dpy_, ctx_);
    eglTerminate(dpy_);
  }
  const char* backend() const override { return "egl"; }
  void make_current() override {
    if (!eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_))
      throw std::runtime_error("egl: eglMakeCurrent without a surface failed (EGL_KHR_surfaceless_context)");
  }

 private:
  EGLDisplay dpy_ = EGL_NO_DISPLAY;
  EGLContext ctx_ = EGL_NO_CONTEXT;
};
#endif

}  // namespace

bool backend_compiled(const std::string& b) {
#ifdef SOFTCONTACT_HAVE_OSMESA
  if (b == "osmesa") return true;
#endif
#ifdef SOFTCONTACT_HAVE_EGL
  if (b == "egl") return true;
#endif
  return false;
}

std::unique_ptr<GlContext> create_context(const std::string& backend) {
  // Pin llvmpipe's thread count unless the user chose one: frames are then reproducible.
  setenv("LP_NUM_THREADS", "2", 0);
  if (backend != "osmesa" && backend != "egl")
    throw std::runtime_error("backend: expected 'osmesa' or 'egl', found '" + backend + "'");
  if (!backend_compiled(backend))
    throw std::runtime_error("backend '" + backend +
                             "' was not compiled in (its development package was missing at build time)");
#ifdef SOFTCONTACT_HAVE_OSMESA
  if (backend == "osmesa") return std::make_unique<OsMesaContext>();
#endif
#ifdef SOFTCONTACT_HAVE_EGL
  if (backend == "egl") return std::make_unique<EglContext>();
#endif
  return nullptr;
}

}  // namespace render
