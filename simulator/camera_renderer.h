#pragma once

// Renders the eye-in-hand camera image with an exact pinhole K (docs/method.md §5).
//
// MuJoCo 2.2 cameras have a vertical field of view, square pixels and a centred
// principal point. Two things make the image match an arbitrary K exactly:
//  - the principal point: after mjv_updateScene the scene camera's frustum
//    (frustum_bottom/top and frustum_center) is replaced by an off-centre one, so
//    MuJoCo renders (cx', cy) directly, with no cropping;
//  - fx != fy (816.1 vs 800.6 in the reference K): OpenGL pixels are square, so the
//    image is rendered with f = fy at a width of about 640 fy/fx and stretched
//    horizontally by exactly s = fx / fy with one cv::warpAffine, which also flips
//    the bottom-up rows of mjr_readPixels. Rows map one to one (no vertical
//    resampling); columns are linearly interpolated over a 1.9 % stretch.
// Pixel convention: OpenCV's (pixel centres at integer coordinates). The projection
// test (tests/simulator/camera_renderer_test.cc) checks rendered sphere centroids
// against K to 0.5 px.
//
// Shadows and reflections are off (docs/platform.md: 11.8 ms instead of 21-27 ms
// a frame on llvmpipe). A current GL context is required (gl_context.h).

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace vsgrasp::sim {

/// Makes `scene` (room for `max_geoms`, shadows and reflections off) and an
/// offscreen `context` for `model` on the current GL context: the set-up every
/// offscreen renderer of the project shares. Throws std::runtime_error naming
/// `who` when no offscreen framebuffer is available, with both freed again. On
/// success the caller owns both (mjr_freeContext, mjv_freeScene).
void MakeOffscreenScene(const mjModel* model, int max_geoms, const char* who, mjvScene* scene,
                        mjrContext* context);

struct PinholeIntrinsics {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0;

  Eigen::Matrix3d K() const;
  /// docs/method.md §5's reference camera: 640 x 480,
  /// K = [816.09924 0 391.05409; 0 800.56461 221.07601; 0 0 1].
  static PinholeIntrinsics Reference();
};

class CameraRenderer {
 public:
  /// Prepares rendering of camera `camera_id` of `model`. Throws
  /// std::invalid_argument if the model's offscreen buffer (<visual><global
  /// offwidth offheight>) is too small for the intermediate image, or the
  /// intrinsics are not positive.
  CameraRenderer(const mjModel* model, int camera_id, const PinholeIntrinsics& intrinsics);
  ~CameraRenderer();
  CameraRenderer(const CameraRenderer&) = delete;
  CameraRenderer& operator=(const CameraRenderer&) = delete;

  /// Renders the current state of `data` into `rgb` (CV_8UC3, RGB, rows top-down,
  /// width x height of the intrinsics). Reuses `rgb`'s buffer when it fits.
  void Render(const mjModel* model, mjData* data, cv::Mat* rgb);

  /// Re-uploads textures (call after changing model->tex_rgb).
  void UploadTextures(const mjModel* model);

  const PinholeIntrinsics& intrinsics() const { return intrinsics_; }
  int render_width_px() const { return render_width_; }

 private:
  PinholeIntrinsics intrinsics_;
  int camera_id_;
  int render_width_ = 0;  // intermediate image, rendered with f = fy
  double render_cx_ = 0;  // its principal point column
  double stretch_ = 1;    // fx / fy
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption option_;
  mjrContext context_;
  cv::Mat raw_;             // bottom-up RGB from mjr_readPixels
  cv::Matx23d dst_to_raw_;  // inverse affine map for cv::warpAffine
};

}  // namespace vsgrasp::sim
