#include "simulator/camera_renderer.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "common/base/assert.h"

namespace vsgrasp::sim {

Eigen::Matrix3d PinholeIntrinsics::K() const {
  Eigen::Matrix3d K;
  K << fx_px, 0, cx_px, 0, fy_px, cy_px, 0, 0, 1;
  return K;
}

PinholeIntrinsics PinholeIntrinsics::Reference() {
  PinholeIntrinsics k;
  k.width_px = 640;
  k.height_px = 480;
  k.fx_px = 816.09924;
  k.fy_px = 800.56461;
  k.cx_px = 391.05409;
  k.cy_px = 221.07601;
  return k;
}

void MakeOffscreenScene(const mjModel* model, int max_geoms, const char* who, mjvScene* scene,
                        mjrContext* context) {
  mjv_defaultScene(scene);
  mjv_makeScene(model, scene, max_geoms);
  scene->flags[mjRND_SHADOW] = 0;
  scene->flags[mjRND_REFLECTION] = 0;
  mjr_defaultContext(context);
  mjr_makeContext(model, context, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, context);
  if (context->currentBuffer != mjFB_OFFSCREEN) {
    mjr_freeContext(context);
    mjv_freeScene(scene);
    throw std::runtime_error(std::string(who) +
                             ": no offscreen framebuffer (is a GL context current?)");
  }
}

CameraRenderer::CameraRenderer(const mjModel* model, int camera_id,
                               const PinholeIntrinsics& intrinsics)
    : intrinsics_(intrinsics), camera_id_(camera_id) {
  const PinholeIntrinsics& k = intrinsics_;
  VSGRASP_THROW_UNLESS(k.width_px > 0 && k.height_px > 0 && k.fx_px > 0 && k.fy_px > 0);
  VSGRASP_THROW_UNLESS(camera_id >= 0 && camera_id < model->ncam);
  stretch_ = k.fx_px / k.fy_px;
  // Output column u samples the render at u' = (u - cx) / s + cx'. Two columns of
  // margin on each side keep bilinear sampling inside the rendered image.
  constexpr int kMargin = 2;
  render_cx_ = k.cx_px / stretch_ + kMargin;
  render_width_ = static_cast<int>(std::ceil((k.width_px - 1) / stretch_)) + 2 * kMargin + 1;
  if (render_width_ > model->vis.global.offwidth || k.height_px > model->vis.global.offheight) {
    throw std::invalid_argument("CameraRenderer: the model's offscreen buffer is " +
                                std::to_string(model->vis.global.offwidth) + " x " +
                                std::to_string(model->vis.global.offheight) + ", needs at least " +
                                std::to_string(render_width_) + " x " +
                                std::to_string(k.height_px) +
                                " (set <visual><global offwidth offheight>)");
  }
  dst_to_raw_ = cv::Matx23d(1.0 / stretch_, 0.0, render_cx_ - k.cx_px / stretch_,  //
                            0.0, -1.0, k.height_px - 1.0);

  mjv_defaultCamera(&camera_);
  camera_.type = mjCAMERA_FIXED;
  camera_.fixedcamid = camera_id;
  mjv_defaultOption(&option_);
  for (int i = 0; i < mjNGROUP; ++i) option_.sitegroup[i] = 0;  // sites are markers, not scenery
  MakeOffscreenScene(model, 2000, "CameraRenderer", &scene_, &context_);
  scene_.flags[mjRND_SKYBOX] = 0;
  raw_.create(k.height_px, render_width_, CV_8UC3);
}

CameraRenderer::~CameraRenderer() {
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
}

void CameraRenderer::UploadTextures(const mjModel* model) {
  for (int t = 0; t < model->ntex; ++t) mjr_uploadTexture(model, &context_, t);
}

void CameraRenderer::Render(const mjModel* model, mjData* data, cv::Mat* rgb) {
  const PinholeIntrinsics& k = intrinsics_;
  mjv_updateScene(model, data, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  // Replace the symmetric frustum by the one of K. Derivation: glFrustum(l, r, b,
  // t, n, f) maps eye coordinates (x, y, z), z < 0, to
  // x_ndc = (2n/(r-l)) x/(-z) - (r+l)/(r-l), likewise y with (b, t); the window
  // coordinate is x_w = W/2 (1 + x_ndc). With OpenCV's u = x_w - 1/2, v = H - 1/2 - y_w
  // and the camera point (X, Y, Z) = (x, -y, -z):
  //   fy = H n / (t - b),   cy = H/2 - 1/2 + (H/2) (t + b)/(t - b),
  // and for the columns, MuJoCo setting l, r = c -+ h with h = (W/2H)(t - b) (square
  // pixels, so fx' = fy):   cx' = W/2 (1 - c/h) - 1/2.
  const double H = k.height_px, W = render_width_;
  for (int e = 0; e < 2; ++e) {
    mjvGLCamera& cam = scene_.camera[e];
    const double n = cam.frustum_near;
    const double height = H * n / k.fy_px;                            // t - b
    const double sum = height * (k.cy_px + 0.5 - H / 2.0) * 2.0 / H;  // t + b
    cam.frustum_top = static_cast<float>((sum + height) / 2.0);
    cam.frustum_bottom = static_cast<float>((sum - height) / 2.0);
    const double half_width = 0.5 * (W / H) * height;
    cam.frustum_center = static_cast<float>(half_width * (1.0 - (render_cx_ + 0.5) * 2.0 / W));
  }
  const mjrRect viewport = {0, 0, render_width_, k.height_px};
  mjr_render(viewport, &scene_, &context_);
  mjr_readPixels(raw_.data, nullptr, viewport, &context_);
  rgb->create(k.height_px, k.width_px, CV_8UC3);
  cv::warpAffine(raw_, *rgb, dst_to_raw_, rgb->size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REPLICATE);
}

}  // namespace vsgrasp::sim
