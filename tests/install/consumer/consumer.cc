// A user's program against an installed vsgrasp (tests/install/install_test.sh).
// It includes every installed header (all_headers.h, which the test generates
// from the installed include/vsgrasp/), so a header that needs one that was not
// installed fails to compile; then it uses the libraries: prints a mark with
// the mark codec, finds it with the detector, runs the kinematics, encodes an
// LCM message and a frame of each driver protocol. Prints one JSON line; exit 0 when everything
// agreed.

#include <cmath>
#include <cstdio>
#include <vector>

#include "all_headers.h"

int main() {
  // The mark codec: a printed mark with a payload, pasted into a camera frame.
  vsgrasp::MarkSpec spec;
  spec.payload_text = "Cu108*08*12gMmf;v1;D080";
  const double px_per_mm = 4;
  const cv::Mat texture = vsgrasp::RenderMark(spec, px_per_mm, 2);
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(60, 140, 90));
  texture.copyTo(image(cv::Rect(100, 80, texture.cols, texture.rows)));

  // The detector.
  vsgrasp::MarkDetector detector;
  std::vector<vsgrasp::MarkDetection> marks;
  const bool detected = detector.Detect(image, &marks) == vsgrasp::MarkDetectStatus::kOk &&
                        marks.size() == 1 && marks[0].payload.ok;
  // The ring's centre is the mark plane's origin, rendered, offset by where the
  // texture was pasted.
  const cv::Vec3d centre = vsgrasp::MarkPlaneToRenderPixels(spec, px_per_mm) * cv::Vec3d(0, 0, 1);
  const double expected_u = 100 + centre[0] / centre[2];
  const double expected_v = 80 + centre[1] / centre[2];
  const double centre_error_px = detected ? std::hypot(marks[0].ring.center_px.x - expected_u,
                                                       marks[0].ring.center_px.y - expected_v)
                                          : -1;

  // The math core.
  const vsgrasp::Transform base_T_ee = vsgrasp::ForwardKinematics(vsgrasp::JointVector::Zero());
  const bool finite = base_T_ee.matrix().allFinite();

  // The generated LCM types.
  vsgrasp_lcm::estop_t estop{};
  estop.engaged = true;
  estop.source = "consumer";
  std::vector<uint8_t> buffer(estop.getEncodedSize());
  vsgrasp_lcm::estop_t decoded{};
  const bool lcm_ok = estop.encode(buffer.data(), 0, buffer.size()) > 0 &&
                      decoded.decode(buffer.data(), 0, buffer.size()) > 0 && decoded.engaged &&
                      decoded.source == "consumer";

  // The drivers' protocols: FRAMP to 1 rad for module 3 (docs/hardware.md §1),
  // and the ARCOS checksum of SYNC0's one data byte.
  const std::string framp = vsgrasp::FormatCandumpFrame(vsgrasp::m5::EncodeFramp(3, 1.0f));
  const uint8_t sync0[] = {0};
  const bool protocols_ok = framp == "0E3#0B040000803F" && vsgrasp::arcos::Checksum(sync0, 1) == 0;

  const bool ok =
      detected && centre_error_px >= 0 && centre_error_px < 1.0 && finite && lcm_ok && protocols_ok;
  std::printf(
      "{\"detected\": %s, \"centre_error_px\": %.3f, \"fk_finite\": %s, \"lcm_round_trip\": %s, "
      "\"channel\": \"%s\", \"framp\": \"%s\"}\n",
      detected ? "true" : "false", centre_error_px, finite ? "true" : "false",
      lcm_ok ? "true" : "false", vsgrasp::channels::kEstop, framp.c_str());
  return ok ? 0 : 1;
}
