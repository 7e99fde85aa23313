#pragma once

// The perception process tests' test image: one mark, fronto-parallel, on a
// plain grey background.

#include <opencv2/core.hpp>

#include "common/mark/mark.h"

namespace vsgrasp::test {

/// The code the scene's mark carries.
inline constexpr char kScenePayload[] = "Wb106*06*24pSmf;v1;D060";

/// A 640x480 grey scene (BGR) with one fronto-parallel mark about 200 px across.
inline cv::Mat SceneWithMark() {
  MarkSpec spec;
  spec.diameter_mm = 60;
  spec.payload_text = kScenePayload;
  spec.margin_mm = 4;
  const cv::Mat label = RenderMark(spec, 200.0 / 60.0);
  cv::Mat scene(480, 640, CV_8UC3, cv::Scalar(120, 130, 125));
  label.copyTo(scene(cv::Rect(200, 120, label.cols, label.rows)));
  return scene;
}

}  // namespace vsgrasp::test
