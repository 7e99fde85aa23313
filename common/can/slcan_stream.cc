#include "common/can/slcan_stream.h"

#include <string_view>

namespace vsgrasp {

bool SlcanStreamParser::Push(uint8_t byte, SlcanEvent* event) {
  if (byte == 0x07) {
    if (line_.Clear()) ++stats_.bad_lines;  // a partial line cut short
    ++stats_.errors;
    event->kind = SlcanEventKind::kError;
    return true;
  }
  std::string_view line;
  bool overlong = false;
  if (!line_.Push(byte, &line, &overlong)) return false;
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
