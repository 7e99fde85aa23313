#pragma once

// A headless OpenGL context on the CPU (Mesa llvmpipe), for MuJoCo's offscreen
// renderer. EGL with the surfaceless platform, as docs/platform.md found to work
// with no X server: eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA), a config
// with EGL_PBUFFER_BIT and EGL_OPENGL_BIT, desktop GL (MuJoCo 2.2 needs the
// compatibility profile), made current with no surface.

namespace vsgrasp::sim {

class HeadlessGlContext {
 public:
  /// Creates the context and makes it current on this thread. Throws
  /// std::runtime_error naming the EGL call that failed.
  HeadlessGlContext();
  ~HeadlessGlContext();
  HeadlessGlContext(const HeadlessGlContext&) = delete;
  HeadlessGlContext& operator=(const HeadlessGlContext&) = delete;

  void MakeCurrent();

 private:
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
};

}  // namespace vsgrasp::sim
