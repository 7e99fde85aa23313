// The rendered eye-in-hand image matches the published intrinsics: points projected
// with K and the camera pose land where MuJoCo draws them (within 0.5 px),
// and a mark's label appears where and how (not mirrored) the projection says.

#include "simulator/camera_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <vector>

#include "common/mark/mark.h"
#include "perception/mark_detector.h"
#include "simulator/gl_context.h"
#include "simulator/world.h"
#include "tests/simulator/test_scene.h"

namespace vsgrasp::sim {
namespace {

Eigen::Vector2d Project(const PinholeIntrinsics& k, const Transform& world_T_cam,
                        const Eigen::Vector3d& p_world_cm) {
  const Eigen::Vector3d p = world_T_cam.inverse() * p_world_cm;
  return {k.fx_px * p.x() / p.z() + k.cx_px, k.fy_px * p.y() / p.z() + k.cy_px};
}

// Set VSGRASP_SIM_TEST_IMAGES=<dir> to keep the rendered images for inspection.
void MaybeSave(const cv::Mat& rgb, const std::string& name) {
  if (const char* dir = std::getenv("VSGRASP_SIM_TEST_IMAGES")) {
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    cv::imwrite(std::string(dir) + "/" + name + ".png", bgr);
  }
}

const std::array<double, 4> kArmLookingForward = {0.0, 0.6, 0.3, -1.3};

class CameraRendererTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { gl_ = new HeadlessGlContext(); }
  static void TearDownTestSuite() { delete gl_; }
  static HeadlessGlContext* gl_;
};
HeadlessGlContext* CameraRendererTest::gl_ = nullptr;

TEST_F(CameraRendererTest, ReferenceIntrinsicsAreMethods) {
  const PinholeIntrinsics k = PinholeIntrinsics::Reference();
  EXPECT_EQ(k.width_px, 640);
  EXPECT_EQ(k.height_px, 480);
  EXPECT_DOUBLE_EQ(k.K()(0, 0), 816.09924);
  EXPECT_DOUBLE_EQ(k.K()(1, 1), 800.56461);
  EXPECT_DOUBLE_EQ(k.K()(0, 2), 391.05409);
  EXPECT_DOUBLE_EQ(k.K()(1, 2), 221.07601);
}

TEST_F(CameraRendererTest, SpheresAtKnownPositionsAppearAtTheirProjectionWithinHalfAPixel) {
  const PinholeIntrinsics k = PinholeIntrinsics::Reference();
  // Pass 1: where is the camera for this arm pose?
  Transform world_T_cam;
  {
    World world(test::WriteTestScene(""));
    world.SetArmPositions(kArmLookingForward);
    world_T_cam = world.world_T_cam_cm();
  }
  // Targets spread over the image (the jaws occupy the bottom rows) and in depth.
  struct Target {
    Eigen::Vector2d uv;
    Eigen::Vector3d world_cm;
  };
  std::vector<Target> targets;
  std::ostringstream spheres;
  int n = 0;
  for (double v : {30.0, 120.0, 221.07601, 330.0, 420.0}) {
    for (double u : {40.0, 170.0, 391.05409, 500.0, 605.0}) {
      const double z_cm = 40.0 + 9.0 * (n % 7);
      const Eigen::Vector3d p_cam((u - k.cx_px) / k.fx_px * z_cm, (v - k.cy_px) / k.fy_px * z_cm,
                                  z_cm);
      const Eigen::Vector3d p_world = world_T_cam * p_cam;
      targets.push_back({{u, v}, p_world});
      const double radius_m = 0.01 * z_cm * 4.0 / k.fy_px;  // about 4 px
      spheres << "<geom type=\"sphere\" contype=\"0\" conaffinity=\"0\" material=\"glow\" size=\""
              << radius_m << "\" pos=\"" << p_world.x() / 100 << " " << p_world.y() / 100 << " "
              << p_world.z() / 100 << "\"/>\n";
      ++n;
    }
  }
  // Pass 2: render them, lit by their own emission only; with the scene's 4x
  // multisampling and without it (scenario camera.antialias_samples 0).
  double worst = 0;
  for (const int samples : {4, 0}) {
    SCOPED_TRACE("offsamples " + std::to_string(samples));
    World world(test::WriteTestScene(
        spheres.str(),
        "<global offwidth=\"800\" offheight=\"600\"/><quality shadowsize=\"0\" offsamples=\"" +
            std::to_string(samples) +
            "\"/>"
            "<headlight ambient=\"0 0 0\" diffuse=\"0 0 0\" specular=\"0 0 0\"/>",
        "<material name=\"glow\" rgba=\"1 1 1 1\" emission=\"1\" specular=\"0\" "
        "shininess=\"0\"/>"));
    world.SetArmPositions(kArmLookingForward);
    CameraRenderer renderer(world.model(), world.CameraId(), k);
    cv::Mat rgb;
    renderer.Render(world.model(), world.data(), &rgb);
    MaybeSave(rgb, "spheres");
    ASSERT_EQ(rgb.cols, 640);
    ASSERT_EQ(rgb.rows, 480);
    cv::Mat gray, mask, labels, stats, centroids;
    cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
    cv::threshold(gray, mask, 5, 255, cv::THRESH_BINARY);
    const int count = cv::connectedComponentsWithStats(mask, labels, stats, centroids);
    // Intensity-weighted centroid of each blob (anti-aliased edges carry sub-pixel
    // information).
    std::vector<Eigen::Vector3d> sums(count, Eigen::Vector3d::Zero());
    for (int r = 0; r < gray.rows; ++r) {
      for (int c = 0; c < gray.cols; ++c) {
        const int l = labels.at<int>(r, c);
        if (l == 0) continue;
        const double w = gray.at<uint8_t>(r, c);
        sums[l] += Eigen::Vector3d(w * c, w * r, w);
      }
    }
    ASSERT_EQ(count - 1, static_cast<int>(targets.size())) << "one blob per sphere";
    for (const Target& t : targets) {
      double best = 1e9;
      for (int l = 1; l < count; ++l) {
        const Eigen::Vector2d c(sums[l].x() / sums[l].z(), sums[l].y() / sums[l].z());
        best = std::min(best, (c - t.uv).norm());
      }
      EXPECT_LT(best, 0.5) << "sphere expected at " << t.uv.transpose();
      // The projection of the sphere's centre with K and the pose is the target.
      EXPECT_LT((Project(k, world_T_cam, t.world_cm) - t.uv).norm(), 1e-6);
      worst = std::max(worst, best);
    }
  }
  RecordProperty("worst_centroid_error_px", std::to_string(worst));
  std::printf("worst sphere centroid error: %.3f px over %zu spheres\n", worst, targets.size());
}

// A label seen by the camera must look like the mark generator's image mapped by
// the projection of the label's corners; the mirrored image must not (a mirrored
// QR code does not decode).
TEST_F(CameraRendererTest, MarkLabelAppearsWhereProjectedAndNotMirrored) {
  World world(World::DefaultSceneFile());
  world.SetBasePose({0.5, 0.15, 0.0});
  world.SetArmPositions({0, 0.25, 0, -1.5});
  const PinholeIntrinsics k = PinholeIntrinsics::Reference();
  CameraRenderer renderer(world.model(), world.CameraId(), k);
  cv::Mat rgb;
  renderer.Render(world.model(), world.data(), &rgb);
  MaybeSave(rgb, "cup_label");

  const MarkInfo* cup = nullptr;
  for (const MarkInfo& m : world.marks()) {
    if (m.object_body == "cup") cup = &m;
  }
  ASSERT_NE(cup, nullptr);
  const mjModel* m = world.model();
  const int geom = mj_name2id(m, mjOBJ_GEOM, cup->label_geom.c_str());
  const mjtNum* xpos = world.data()->geom_xpos + 3 * geom;
  const mjtNum* xmat = world.data()->geom_xmat + 9 * geom;
  Eigen::Matrix3d R;
  R << xmat[0], xmat[1], xmat[2], xmat[3], xmat[4], xmat[5], xmat[6], xmat[7], xmat[8];
  const double h = m->geom_size[3 * geom], t = m->geom_size[3 * geom + 2];
  auto corner = [&](double x, double y) {
    const Eigen::Vector3d p =
        Eigen::Vector3d(xpos[0], xpos[1], xpos[2]) + R * Eigen::Vector3d(x, y, t);
    const Eigen::Vector2d uv = Project(k, world.world_T_cam_cm(), 100.0 * p);
    return cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
  };
  // Label image top-left = label (-x, +y); x to the right, y up (home.xml).
  const std::vector<cv::Point2f> image_corners = {corner(-h, h), corner(h, h), corner(h, -h),
                                                  corner(-h, -h)};
  for (const cv::Point2f& p : image_corners) {
    ASSERT_TRUE(p.x > 0 && p.x < 639 && p.y > 0 && p.y < 479) << "label not fully in view: " << p;
  }
  MarkSpec spec;
  spec.diameter_mm = cup->diameter_mm;
  spec.margin_mm = cup->margin_mm;
  spec.payload_text = cup->payload_text;
  const cv::Mat mark = RenderMark(spec, 8.0);
  const float s = static_cast<float>(mark.cols);
  const std::vector<cv::Point2f> mark_corners = {
      {-0.5f, -0.5f}, {s - 0.5f, -0.5f}, {s - 0.5f, s - 0.5f}, {-0.5f, s - 0.5f}};
  const cv::Mat H = cv::getPerspectiveTransform(mark_corners, image_corners);

  // Compare over the code square only (side 0.5 D, common/mark/mark.h): the ring is
  // symmetric and would correlate with a mirrored mark too.
  const double c = 0.5 * kMarkCodeSideToOuterDiameter * cup->diameter_mm / 1000.0;
  const std::vector<cv::Point2f> code_corners = {corner(-c, c), corner(c, c), corner(c, -c),
                                                 corner(-c, -c)};
  cv::Mat gray;
  cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
  auto correlation = [&](const cv::Mat& mark_bgr) {
    cv::Mat mark_gray, warped, region(gray.size(), CV_8U, cv::Scalar(0));
    cv::cvtColor(mark_bgr, mark_gray, cv::COLOR_BGR2GRAY);
    cv::warpPerspective(mark_gray, warped, H, gray.size(), cv::INTER_AREA);
    std::vector<cv::Point> poly;
    for (const cv::Point2f& p : code_corners) poly.emplace_back(cvRound(p.x), cvRound(p.y));
    cv::fillConvexPoly(region, poly, cv::Scalar(255));
    cv::Mat a, b;
    gray.convertTo(a, CV_64F);
    warped.convertTo(b, CV_64F);
    cv::Scalar ma, sa, mb, sb;
    cv::meanStdDev(a, ma, sa, region);
    cv::meanStdDev(b, mb, sb, region);
    cv::Mat prod = (a - ma[0]).mul(b - mb[0]);
    return cv::mean(prod, region)[0] / (sa[0] * sb[0]);
  };
  cv::Mat mirrored;
  cv::flip(mark, mirrored, 1);
  const double ncc = correlation(mark);
  const double ncc_mirrored = correlation(mirrored);
  std::printf("label NCC %.3f (mirrored %.3f)\n", ncc, ncc_mirrored);
  EXPECT_GT(ncc, 0.8);
  EXPECT_LT(ncc_mirrored, ncc - 0.2);
}

// World::world_T_mark_cm is the printed convention (x right, y down as
// printed, z into the label): the mark detector's identified points, at
// known positions (mm) on the print, land where that frame projects them;
// and z_m points from the label into its object.
TEST_F(CameraRendererTest, MarkFrameIsThePrintedConventionOfTheDetectorsPoints) {
  World world(World::DefaultSceneFile());
  world.SetBasePose({0.5, 0.15, 0.0});
  world.SetArmPositions({0, 0.25, 0, -1.5});
  const PinholeIntrinsics k = PinholeIntrinsics::Reference();
  CameraRenderer renderer(world.model(), world.CameraId(), k);
  cv::Mat rgb, bgr;
  renderer.Render(world.model(), world.data(), &rgb);
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  MarkDetectorConfig config;
  config.ring.K = cv::Matx33d(k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
  MarkDetector detector(config);
  std::vector<MarkDetection> marks;
  ASSERT_EQ(detector.Detect(bgr, &marks), MarkDetectStatus::kOk);
  const MarkDetection* cup = nullptr;
  for (const MarkDetection& m : marks)
    if (m.payload_raw && m.payload_raw->rfind("Rc1", 0) == 0) cup = &m;
  ASSERT_NE(cup, nullptr) << marks.size() << " marks, none decoded as the cup's";
  const Transform world_T_mark = world.world_T_mark_cm("cup");
  int n = 0;
  double worst = 0;
  for (const MarkPoint& p : cup->points) {
    if (p.mark_mm.x == 0 && p.mark_mm.y == 0) continue;
    const Eigen::Vector2d uv =
        Project(k, world.world_T_cam_cm(),
                world_T_mark * Eigen::Vector3d(p.mark_mm.x / 10, p.mark_mm.y / 10, 0));
    worst = std::max(worst, (uv - Eigen::Vector2d(p.px.x, p.px.y)).norm());
    ++n;
  }
  EXPECT_GE(n, 4);
  EXPECT_LT(worst, 1.5) << "over " << n << " points";
  std::printf("detector points vs world_T_mark_cm projection: worst %.2f px over %d\n", worst, n);
  // z into the label: from the label's centre toward the cup's axis.
  const Eigen::Vector3d to_axis =
      world.world_T_body_cm("cup").translation() - world_T_mark.translation();
  EXPECT_GT(world_T_mark.linear().col(2).dot(to_axis.normalized()), 0.99);
  // y down as printed: the label is upright.
  EXPECT_GT(world_T_mark.linear().col(1).dot(-Eigen::Vector3d::UnitZ()), 0.99);
  EXPECT_THROW(world.world_T_mark_cm("blue_ball"), std::invalid_argument);
}

TEST_F(CameraRendererTest, TooSmallOffscreenBufferIsAClearError) {
  World world(test::WriteTestScene("", "<global offwidth=\"320\" offheight=\"240\"/>"));
  EXPECT_THROW(CameraRenderer(world.model(), world.CameraId(), PinholeIntrinsics::Reference()),
               std::invalid_argument);
}

}  // namespace
}  // namespace vsgrasp::sim
