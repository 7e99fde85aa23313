#pragma once

// --view: a window (GLFW) with an overview of the world that follows the robot and,
// in its top-right corner, the eye-in-hand camera image as published. For people
// watching a run; it never feeds back into the simulation, so a run with and
// without --view is the same run.
//
// The window has its own GL context (EGL on the X11 display, like the headless
// one) and its own mjrContext. Draw() makes it current and releases it again, so
// the caller re-binds the headless context (HeadlessGlContext::MakeCurrent) before
// rendering the camera.

#include <mujoco/mujoco.h>

#include <opencv2/core.hpp>
#include <string>

struct GLFWwindow;

namespace vsgrasp::sim {

class Viewer {
 public:
  /// True when the environment names a display (DISPLAY or WAYLAND_DISPLAY).
  static bool DisplayAvailable();

  /// Opens the window. Throws std::runtime_error naming what failed (no display,
  /// GLFW init, window or context creation).
  explicit Viewer(const mjModel* model);
  ~Viewer();
  Viewer(const Viewer&) = delete;
  Viewer& operator=(const Viewer&) = delete;

  /// Draws the current state and the latest camera image (RGB, top-down rows; may
  /// be empty). Returns false once the user has closed the window.
  bool Draw(const mjModel* model, mjData* data, const cv::Mat& camera_rgb);

 private:
  GLFWwindow* window_ = nullptr;
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption option_;
  mjrContext context_;
  cv::Mat inset_, inset_flipped_;
  int base_body_ = -1;
};

}  // namespace vsgrasp::sim
