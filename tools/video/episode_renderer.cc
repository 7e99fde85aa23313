#include "tools/video/episode_renderer.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace vsgrasp::video {
namespace {

constexpr double kDegPerRad = 180.0 / M_PI;

// Writes `text` at (x, baseline y) in white on a dark box.
void Label(cv::Mat* img, const std::string& text, int x, int y, double scale) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
  cv::rectangle(*img, cv::Point(x - 4, y - size.height - 4),
                cv::Point(x + size.width + 4, y + baseline + 2), cv::Scalar(30, 30, 30),
                cv::FILLED);
  cv::putText(*img, text, cv::Point(x, y), cv::FONT_HERSHEY_SIMPLEX, scale,
              cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

}  // namespace

void FollowCamera::Update(const sim::BasePose2d& base, double dt_s) {
  const double target[3] = {base.x_m + config_.lookat_ahead_m * std::cos(base.yaw_rad),
                            base.y_m + config_.lookat_ahead_m * std::sin(base.yaw_rad),
                            config_.lookat_height_m};
  const double target_az = base.yaw_rad * kDegPerRad + config_.azimuth_offset_deg;
  if (!initialized_ || dt_s <= 0) {
    std::copy(target, target + 3, lookat_);
    azimuth_deg_ = target_az;
    initialized_ = true;
    return;
  }
  const double a = 1.0 - std::exp(-dt_s / config_.smoothing_tau_s);
  for (int i = 0; i < 3; ++i) lookat_[i] += a * (target[i] - lookat_[i]);
  // The shortest way round, so a heading through +-180 deg does not swing back.
  const double diff = std::remainder(target_az - azimuth_deg_, 360.0);
  azimuth_deg_ += a * diff;
}

void FollowCamera::Fill(const mjModel* model, const mjData* data, mjvCamera* cam) const {
  mjv_defaultCamera(cam);
  cam->type = mjCAMERA_FREE;
  std::copy(lookat_, lookat_ + 3, cam->lookat);
  cam->azimuth = azimuth_deg_;
  cam->elevation = config_.elevation_deg;
  // mjv's free camera sits at lookat - distance * forward, forward =
  // (cos el cos az, cos el sin az, sin el). Cast a ray from lookat backwards and
  // stop short of the first static geom (wall, ceiling, furniture); moving
  // geoms (the robot, objects) are stepped through.
  const double az = azimuth_deg_ / kDegPerRad, el = config_.elevation_deg / kDegPerRad;
  const mjtNum back[3] = {-std::cos(el) * std::cos(az), -std::cos(el) * std::sin(az),
                          -std::sin(el)};
  double distance = config_.distance_m;
  mjtNum start[3] = {lookat_[0], lookat_[1], lookat_[2]};
  double travelled = 0;
  for (int hop = 0; hop < 8 && travelled < config_.distance_m; ++hop) {
    int geom = -1;
    const mjtNum hit = mj_ray(model, data, start, back, nullptr, 1, -1, &geom);
    if (hit < 0 || travelled + hit >= config_.distance_m) break;
    if (geom >= 0 && model->body_weldid[model->geom_bodyid[geom]] == 0) {
      distance = std::max(config_.min_distance_m, travelled + hit - 0.15);
      break;
    }
    travelled += hit + 1e-3;
    for (int i = 0; i < 3; ++i) start[i] = lookat_[i] + travelled * back[i];
  }
  cam->distance = distance;
}

FreeViewRenderer::FreeViewRenderer(const mjModel* model, int width_px, int height_px)
    : width_(width_px), height_(height_px) {
  if (width_px > model->vis.global.offwidth || height_px > model->vis.global.offheight) {
    throw std::invalid_argument("FreeViewRenderer: the model's offscreen buffer is " +
                                std::to_string(model->vis.global.offwidth) + " x " +
                                std::to_string(model->vis.global.offheight) + ", needs " +
                                std::to_string(width_px) + " x " + std::to_string(height_px));
  }
  mjv_defaultOption(&option_);
  for (int i = 0; i < mjNGROUP; ++i) option_.sitegroup[i] = 0;
  sim::MakeOffscreenScene(model, 4000, "FreeViewRenderer", &scene_, &context_);
  raw_.create(height_px, width_px, CV_8UC3);
}

FreeViewRenderer::~FreeViewRenderer() {
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
}

void FreeViewRenderer::Render(const mjModel* model, mjData* data, const mjvCamera& camera,
                              cv::Mat* rgb) {
  mjvCamera cam = camera;
  mjv_updateScene(model, data, &option_, nullptr, &cam, mjCAT_ALL, &scene_);
  const mjrRect viewport = {0, 0, width_, height_};
  mjr_render(viewport, &scene_, &context_);
  mjr_readPixels(raw_.data, nullptr, viewport, &context_);
  cv::flip(raw_, *rgb, 0);  // mjr_readPixels gives rows bottom-up
}

EpisodeRenderer::EpisodeRenderer(sim::World* world, const FollowCameraConfig& follow)
    : world_(world), follow_(follow) {
  const sim::PinholeIntrinsics k = sim::PinholeIntrinsics::Reference();
  view_width_ = k.width_px;
  view_height_ = k.height_px;
  eye_gl_.MakeCurrent();
  eye_ = std::make_unique<sim::CameraRenderer>(world_->model(), world_->CameraId(), k);
  outside_gl_.MakeCurrent();
  outside_ = std::make_unique<FreeViewRenderer>(world_->model(), view_width_, view_height_);
}

EpisodeRenderer::~EpisodeRenderer() {
  // Each MuJoCo context is freed in its own GL context.
  eye_gl_.MakeCurrent();
  eye_.reset();
  outside_gl_.MakeCurrent();
  outside_.reset();
}

void EpisodeRenderer::Render(const std::string& caption, double dt_s, cv::Mat* bgr) {
  eye_gl_.MakeCurrent();
  eye_->Render(world_->model(), world_->data(), &eye_rgb_);
  follow_.Update(world_->BasePose(), dt_s);
  mjvCamera cam;
  follow_.Fill(world_->model(), world_->data(), &cam);
  outside_gl_.MakeCurrent();
  outside_->Render(world_->model(), world_->data(), cam, &outside_rgb_);

  bgr->create(height_px(), width_px(), CV_8UC3);
  bgr->setTo(cv::Scalar(45, 45, 45));
  cv::Mat left = (*bgr)(cv::Rect(0, 0, view_width_, view_height_));
  cv::Mat right = (*bgr)(cv::Rect(view_width_, 0, view_width_, view_height_));
  cv::cvtColor(eye_rgb_, left, cv::COLOR_RGB2BGR);
  cv::cvtColor(outside_rgb_, right, cv::COLOR_RGB2BGR);
  Label(&left, "eye-in-hand camera, re-rendered from the logged state", 8, 22, 0.5);
  Label(&right, "outside view, following the robot", 8, 22, 0.5);
  cv::line(*bgr, cv::Point(view_width_, 0), cv::Point(view_width_, view_height_ - 1),
           cv::Scalar(45, 45, 45), 2);
  cv::putText(*bgr, caption, cv::Point(10, view_height_ + 27), cv::FONT_HERSHEY_SIMPLEX, 0.65,
              cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

}  // namespace vsgrasp::video
