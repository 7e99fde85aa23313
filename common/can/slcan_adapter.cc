#include "common/can/slcan_adapter.h"

#include <string_view>

namespace vsgrasp {

void SlcanAdapter::Answer(SlcanAdapterStep* step, bool accepted, char transmit_ack) {
  step->accepted = accepted;
  if (!accepted) {
    step->reply[0] = 0x07;
    step->reply_length = 1;
  } else if (transmit_ack != 0) {
    step->reply[0] = transmit_ack;
    step->reply[1] = '\r';
    step->reply_length = 2;
  } else {
    step->reply[0] = '\r';
    step->reply_length = 1;
  }
}

bool SlcanAdapter::Push(uint8_t byte, SlcanAdapterStep* step) {
  std::string_view line;
  bool overlong = false;
  if (!line_.Push(byte, &line, &overlong)) return false;
  *step = SlcanAdapterStep();
  if (overlong) {
    Answer(step, false);
    return true;
  }
  if (line.empty()) {
    step->command = SlcanHostCommand::kFlush;
    Answer(step, true);
    return true;
  }
  switch (line[0]) {
    case 'S':
      step->command = SlcanHostCommand::kSetBitrate;
      step->bitrate_bps = line.size() == 2 ? SlcanBitrateFromCode(line[1]) : 0;
      if (step->bitrate_bps == 0 || open_) {
        Answer(step, false);
      } else {
        bitrate_bps_ = step->bitrate_bps;
        Answer(step, true);
      }
      return true;
    case 'O':
      step->command = SlcanHostCommand::kOpen;
      if (line.size() != 1 || open_ || bitrate_bps_ == 0) {
        Answer(step, false);
      } else {
        open_ = true;
        Answer(step, true);
      }
      return true;
    case 'C':
      step->command = SlcanHostCommand::kClose;
      if (line.size() != 1) {
        Answer(step, false);
      } else {
        open_ = false;
        Answer(step, true);
      }
      return true;
    case 't':
    case 'T':
    case 'r':
    case 'R': {
      step->command = SlcanHostCommand::kTransmit;
      const SlcanFrameParse parse = ParseSlcanFrame(line);
      if (!open_ || !parse.ok()) {
        Answer(step, false);
      } else {
        step->frame = parse.frame;
        Answer(step, true, parse.frame.extended ? 'Z' : 'z');
      }
      return true;
    }
    default:
      step->command = SlcanHostCommand::kInvalid;
      Answer(step, false);
      return true;
  }
}

}  // namespace vsgrasp
