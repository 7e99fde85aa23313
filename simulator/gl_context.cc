#include "simulator/gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>
#include <stdexcept>
#include <string>

namespace vsgrasp::sim {
namespace {

[[noreturn]] void Fail(const char* what) {
  throw std::runtime_error(std::string("headless GL: ") + what + " failed (EGL error 0x" + [] {
    char buf[16];
    std::snprintf(buf, sizeof(buf), "%x", eglGetError());
    return std::string(buf);
  }() + ")");
}

}  // namespace

HeadlessGlContext::HeadlessGlContext() {
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display == nullptr) Fail("eglGetProcAddress(eglGetPlatformDisplayEXT)");
  EGLDisplay display =
      get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display == EGL_NO_DISPLAY) Fail("eglGetPlatformDisplayEXT(SURFACELESS_MESA)");
  EGLint major = 0, minor = 0;
  if (eglInitialize(display, &major, &minor) != EGL_TRUE) Fail("eglInitialize");
  const EGLint config_attribs[] = {EGL_RED_SIZE,
                                   8,
                                   EGL_GREEN_SIZE,
                                   8,
                                   EGL_BLUE_SIZE,
                                   8,
                                   EGL_ALPHA_SIZE,
                                   8,
                                   EGL_DEPTH_SIZE,
                                   24,
                                   EGL_STENCIL_SIZE,
                                   8,
                                   EGL_COLOR_BUFFER_TYPE,
                                   EGL_RGB_BUFFER,
                                   EGL_SURFACE_TYPE,
                                   EGL_PBUFFER_BIT,
                                   EGL_RENDERABLE_TYPE,
                                   EGL_OPENGL_BIT,
                                   EGL_NONE};
  EGLConfig config;
  EGLint num_configs = 0;
  if (eglChooseConfig(display, config_attribs, &config, 1, &num_configs) != EGL_TRUE ||
      num_configs < 1) {
    eglTerminate(display);
    Fail("eglChooseConfig");
  }
  if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) {
    eglTerminate(display);
    Fail("eglBindAPI(EGL_OPENGL_API)");
  }
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
  if (context == EGL_NO_CONTEXT) {
    eglTerminate(display);
    Fail("eglCreateContext");
  }
  display_ = display;
  context_ = context;
  MakeCurrent();
}

void HeadlessGlContext::MakeCurrent() {
  if (eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) != EGL_TRUE) {
    Fail("eglMakeCurrent");
  }
}

HeadlessGlContext::~HeadlessGlContext() {
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(display_, context_);
  eglTerminate(display_);
}

}  // namespace vsgrasp::sim
