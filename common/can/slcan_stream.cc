#include "common/can/slcan_stream.h"

#include <string_view>

namespace vsgrasp {

bool SlcanStreamParser::Push(uint8_t byte, SlcanEvent* event) {
  if (byte == '\n') return false;
  if (byte == 0x07) {
    if (length_ > 0 || overlong_) ++stats_.bad_lines;  // a partial line cut short
    length_ = 0;
    overlong_ = false;
    ++stats_.errors;
    event->kind = SlcanEventKind::kError;
    return true;
  }
  if (byte != '\r') {
    if (length_ < kSlcanMaxLineChars) {
      line_[length_++] = static_cast<char>(byte);
    } else {
      overlong_ = true;
    }
    return false;
  }
  // End of a line.
  const std::string_view line(line_, length_);
  const bool overlong = overlong_;
  length_ = 0;
  overlong_ = false;
  if (overlong) {
    ++stats_.bad_lines;
    event->kind = SlcanEventKind::kBadLine;
    event->line_error = SlcanLineError::kOverlong;
    return true;
  }
  if (line.empty()) {
    ++stats_.oks;
    event->kind = SlcanEventKind::kOk;
    return true;
  }
  if (line == "z" || line == "Z") {
    ++stats_.transmitted;
    event->kind = SlcanEventKind::kTransmitted;
    return true;
  }
  const SlcanFrameParse parse = ParseSlcanFrame(line);
  if (!parse.ok()) {
    ++stats_.bad_lines;
    event->kind = SlcanEventKind::kBadLine;
    event->line_error = parse.error;
    return true;
  }
  ++stats_.frames;
  event->kind = SlcanEventKind::kFrame;
  event->frame = parse.frame;
  return true;
}

}  // namespace vsgrasp
