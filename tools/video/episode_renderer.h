#pragma once

// The frames of vsgrasp-video: the eye-in-hand camera re-rendered from a replayed
// state (simulator/camera_renderer.h, exact K) beside an outside view from a free
// camera that follows the robot, over a caption band.
//
// The two views render in two headless GL contexts (one each): a MuJoCo offscreen
// context binds its framebuffer once (mjr_setBuffer) and CameraRenderer relies on
// that binding, so the outside view must not rebind it under the camera's context.

#include <mujoco/mujoco.h>

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "simulator/camera_renderer.h"
#include "simulator/gl_context.h"
#include "simulator/world.h"

namespace vsgrasp::video {

/// The outside view: a MuJoCo free camera looking at a point above the base,
/// from behind and beside it, following the base's position and heading through
/// a first-order filter (time constant smoothing_tau_s) so turns do not spin the
/// picture. Pulled in when a wall or another static geom is between it and the
/// robot.
struct FollowCameraConfig {
  double distance_m = 2.4;
  double elevation_deg = -28;      // negative: looking down
  double azimuth_offset_deg = 45;  // from the base's heading; 0 = straight behind
  double lookat_height_m = 0.45;
  double lookat_ahead_m = 0.35;  // ahead of the turning centre, toward the arm
  double smoothing_tau_s = 1.5;
  double min_distance_m = 0.6;
};

/// Pure follower state, separate from rendering so it can be tested.
class FollowCamera {
 public:
  explicit FollowCamera(const FollowCameraConfig& config = {}) : config_(config) {}
  /// Advances the filter to the base pose (x, y, yaw) after dt_s (the first call,
  /// or dt_s <= 0, jumps to it).
  void Update(const sim::BasePose2d& base, double dt_s);
  /// Fills `cam` (type free) for the current state; distance shortened so the
  /// camera stays in front of the nearest static geom of `model` behind it.
  void Fill(const mjModel* model, const mjData* data, mjvCamera* cam) const;

  double azimuth_deg() const { return azimuth_deg_; }
  const double* lookat_m() const { return lookat_; }

 private:
  FollowCameraConfig config_;
  bool initialized_ = false;
  double lookat_[3] = {0, 0, 0};
  double azimuth_deg_ = 0;
};

/// Renders a free-camera view of `model` into RGB images (rows top-down).
class FreeViewRenderer {
 public:
  /// Needs a current GL context. Throws std::invalid_argument if the model's
  /// offscreen buffer is smaller than width x height.
  FreeViewRenderer(const mjModel* model, int width_px, int height_px);
  ~FreeViewRenderer();
  FreeViewRenderer(const FreeViewRenderer&) = delete;
  FreeViewRenderer& operator=(const FreeViewRenderer&) = delete;
  void Render(const mjModel* model, mjData* data, const mjvCamera& camera, cv::Mat* rgb);

 private:
  int width_, height_;
  mjvScene scene_;
  mjvOption option_;
  mjrContext context_;
  cv::Mat raw_;
};

/// Composes one video frame (BGR, 2 W x (H + caption)) from the world's current
/// state: eye view left, outside view right, labels, caption below.
class EpisodeRenderer {
 public:
  /// `world` must outlive this; W x H = the camera's intrinsics (the reference
  /// camera's 640 x 480, as vsgrasp-sim renders).
  EpisodeRenderer(sim::World* world, const FollowCameraConfig& follow = {});
  ~EpisodeRenderer();

  /// Renders the current state of the world. `dt_s`: time since the previous frame
  /// (moves the follow camera's filter).
  void Render(const std::string& caption, double dt_s, cv::Mat* bgr);

  int width_px() const { return 2 * view_width_; }
  int height_px() const { return view_height_ + kCaptionHeight; }
  static constexpr int kCaptionHeight = 40;

 private:
  sim::World* world_;
  int view_width_, view_height_;
  // One GL context per renderer (see the file comment); declared before them so
  // they are destroyed after.
  sim::HeadlessGlContext eye_gl_, outside_gl_;
  std::unique_ptr<sim::CameraRenderer> eye_;
  std::unique_ptr<FreeViewRenderer> outside_;
  FollowCamera follow_;
  cv::Mat eye_rgb_, outside_rgb_;
};

}  // namespace vsgrasp::video
