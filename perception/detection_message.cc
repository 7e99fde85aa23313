#include "perception/detection_message.h"

namespace vsgrasp {

namespace {

void FillEllipse(const Ellipse& e, vsgrasp_lcm::ellipse_t* out) {
  out->center_px[0] = e.center.x;
  out->center_px[1] = e.center.y;
  out->semi_axes_px[0] = e.semi_major;
  out->semi_axes_px[1] = e.semi_minor;
  out->angle_rad = e.angle_rad;
}

void FillPayload(const MarkDetection& m, vsgrasp_lcm::payload_t* out) {
  *out = vsgrasp_lcm::payload_t{};
  out->raw = m.payload_raw.value_or("");
  out->valid = m.payload_raw.has_value() && m.payload.ok;
  if (m.payload_raw && !m.payload.ok) out->error = m.payload.error;
  if (!out->valid) return;
  const Payload& p = m.payload.payload;
  out->name = p.name;
  out->serial = static_cast<int8_t>(p.serial);
  out->length_cm = static_cast<int16_t>(p.length_cm);
  out->width_cm = static_cast<int16_t>(p.width_cm);
  out->height_cm = static_cast<int16_t>(p.height_cm);
  out->material = static_cast<int8_t>(MaterialCode(p.material));
  out->force = static_cast<int8_t>(ForceCode(p.force));
  out->position = static_cast<int8_t>(PositionCode(p.position));
  out->orientation = static_cast<int8_t>(OrientationCode(p.orientation));
  out->diameter_mm = p.diameter_mm ? *p.diameter_mm : 0.0;
}

}  // namespace

void FillDetectionsMessage(const std::vector<MarkDetection>& marks,
                           vsgrasp_lcm::mark_detections_t* msg) {
  msg->marks.resize(marks.size());
  msg->num_marks = static_cast<int32_t>(marks.size());
  for (size_t i = 0; i < marks.size(); ++i) {
    const MarkDetection& m = marks[i];
    vsgrasp_lcm::mark_detection_t& out = msg->marks[i];
    FillEllipse(m.ring.outer, &out.outer);
    FillEllipse(m.ring.inner, &out.inner);
    out.center_px[0] = m.ring.center_px.x;
    out.center_px[1] = m.ring.center_px.y;
    out.center_norm[0] = m.ring.center_normalized.x;
    out.center_norm[1] = m.ring.center_normalized.y;
    out.m00_px = m.ring.m00;
    out.flags = m.flags;
    out.ring_score = m.ring.fill_ratio;
    switch (m.code_type) {
      case CodeType::kQr:
        out.code_type = vsgrasp_lcm::mark_detection_t::CODE_QR;
        break;
      case CodeType::kAprilTag:
        out.code_type = vsgrasp_lcm::mark_detection_t::CODE_APRILTAG;
        break;
      default:
        out.code_type = vsgrasp_lcm::mark_detection_t::CODE_NONE;
        break;
    }
    FillPayload(m, &out.payload);
    out.points.resize(m.points.size());
    out.num_points = static_cast<int32_t>(m.points.size());
    for (size_t k = 0; k < m.points.size(); ++k) {
      out.points[k].id = m.points[k].id;
      out.points[k].px[0] = m.points[k].px.x;
      out.points[k].px[1] = m.points[k].px.y;
      out.points[k].mark_mm[0] = m.points[k].mark_mm.x;
      out.points[k].mark_mm[1] = m.points[k].mark_mm.y;
    }
  }
}

}  // namespace vsgrasp
