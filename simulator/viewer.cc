#include "simulator/viewer.h"

#include <GLFW/glfw3.h>

#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace vsgrasp::sim {
namespace {

std::string GlfwError() {
  const char* description = nullptr;
  glfwGetError(&description);
  return description != nullptr ? description : "no description";
}

constexpr int kInsetWidth = 320, kInsetHeight = 240;

}  // namespace

bool Viewer::DisplayAvailable() {
  const char* x = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  return (x != nullptr && *x != '\0') || (wayland != nullptr && *wayland != '\0');
}

Viewer::Viewer(const mjModel* model) {
  if (!DisplayAvailable()) throw std::runtime_error("--view needs a display: DISPLAY is not set");
  if (glfwInit() != GLFW_TRUE) throw std::runtime_error("--view: glfwInit failed: " + GlfwError());
  // EGL on the window system too: the headless renderer already runs on EGL, and
  // one API keeps GLVND's per-thread current-context bookkeeping simple.
  glfwWindowHint(GLFW_CONTEXT_CREATION_API, GLFW_EGL_CONTEXT_API);
  glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_API);
  window_ = glfwCreateWindow(1024, 768, "vsgrasp-sim", nullptr, nullptr);
  if (window_ == nullptr) {
    // Some drivers have no EGL on X11; the native (GLX) context works as well.
    glfwDefaultWindowHints();
    window_ = glfwCreateWindow(1024, 768, "vsgrasp-sim", nullptr, nullptr);
  }
  if (window_ == nullptr) {
    const std::string why = GlfwError();
    glfwTerminate();
    throw std::runtime_error("--view: cannot open a window: " + why);
  }
  glfwMakeContextCurrent(window_);
  glfwSwapInterval(0);  // never block the simulation on the display's refresh
  mjv_defaultCamera(&camera_);
  camera_.type = mjCAMERA_FREE;
  camera_.distance = 3.0;
  camera_.elevation = -30;
  camera_.azimuth = 150;
  mjv_defaultOption(&option_);
  mjv_defaultScene(&scene_);
  mjv_makeScene(model, &scene_, 4000);
  mjr_defaultContext(&context_);
  mjr_makeContext(model, &context_, mjFONTSCALE_100);
  base_body_ = mj_name2id(model, mjOBJ_BODY, "base");
  glfwMakeContextCurrent(nullptr);
}

Viewer::~Viewer() {
  glfwMakeContextCurrent(window_);
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
  glfwMakeContextCurrent(nullptr);
  glfwDestroyWindow(window_);
  glfwTerminate();
}

bool Viewer::Draw(const mjModel* model, mjData* data, const cv::Mat& camera_rgb) {
  glfwMakeContextCurrent(window_);
  if (base_body_ >= 0) {
    for (int k = 0; k < 3; ++k) camera_.lookat[k] = data->xpos[3 * base_body_ + k];
    camera_.lookat[2] += 0.5;
  }
  mjv_updateScene(model, data, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  mjrRect viewport = {0, 0, 0, 0};
  glfwGetFramebufferSize(window_, &viewport.width, &viewport.height);
  mjr_setBuffer(mjFB_WINDOW, &context_);
  mjr_render(viewport, &scene_, &context_);
  if (!camera_rgb.empty() && viewport.width >= kInsetWidth && viewport.height >= kInsetHeight) {
    cv::resize(camera_rgb, inset_, cv::Size(kInsetWidth, kInsetHeight), 0, 0, cv::INTER_AREA);
    cv::flip(inset_, inset_flipped_, 0);  // MuJoCo draws rows bottom-up
    const mjrRect corner = {viewport.width - kInsetWidth, viewport.height - kInsetHeight,
                            kInsetWidth, kInsetHeight};
    mjr_drawPixels(inset_flipped_.data, nullptr, corner, &context_);
  }
  mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, "vsgrasp-sim", nullptr, &context_);
  glfwSwapBuffers(window_);
  glfwPollEvents();
  const bool open = glfwWindowShouldClose(window_) == 0;
  glfwMakeContextCurrent(nullptr);
  return open;
}

}  // namespace vsgrasp::sim
