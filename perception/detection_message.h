#pragma once

// Converting MarkDetector results into the MARK_DETECTIONS message
// (lcmtypes/mark_detection_t.lcm). Kept apart from the process so tests check
// the conversion without LCM traffic.

#include <vector>

#include "perception/mark_detector.h"
#include "vsgrasp_lcm/mark_detections_t.hpp"

namespace vsgrasp {

/// Fills msg->marks from `marks` (sizes, flags, payload, points; the frame's
/// timing fields are the caller's). Reuses msg's vectors' capacity.
void FillDetectionsMessage(const std::vector<MarkDetection>& marks,
                           vsgrasp_lcm::mark_detections_t* msg);

}  // namespace vsgrasp
