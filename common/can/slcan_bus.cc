#include "common/can/slcan_bus.h"

#include <cstring>
#include <stdexcept>

namespace vsgrasp {

std::unique_ptr<SlcanBus> SlcanBus::Open(const std::string& path, const SlcanOptions& options) {
  if (SlcanBitrateCode(options.bitrate_bps) == 0) {
    throw std::invalid_argument("slcan " + path + ": no SLCAN code for the bit rate " +
                                std::to_string(options.bitrate_bps) +
                                " (10000 20000 50000 100000 125000 250000 500000 800000 1000000)");
  }
  return std::make_unique<SlcanBus>(SerialPort::Open(path, options.serial_baud), options);
}

SlcanBus::SlcanBus(SerialPort port, const SlcanOptions& options)
    : port_(std::move(port)), options_(options) {
  const char code = SlcanBitrateCode(options_.bitrate_bps);
  if (code == 0) {
    throw std::invalid_argument("slcan " + port_.path() + ": no SLCAN code for the bit rate " +
                                std::to_string(options_.bitrate_bps));
  }
  Command("C");  // refused when already closed by some adapters: either is fine
  const char set_bitrate[3] = {'S', code, '\0'};
  if (!Command(set_bitrate)) {
    throw CanBusError("slcan " + port_.path() + ": the adapter refused S" + code + " (bit rate " +
                      std::to_string(options_.bitrate_bps) + ")");
  }
  if (!Command("O")) {
    throw CanBusError("slcan " + port_.path() + ": the adapter refused O (open the channel)");
  }
}

SlcanBus::~SlcanBus() {
  if (port_.fd() < 0) return;
  try {
    const uint8_t close[] = {'C', '\r'};
    port_.Write(close, sizeof(close));
  } catch (const SerialError&) {
    // The adapter is gone; nothing to close.
  }
}

std::string SlcanBus::Describe() const {
  return "slcan:" + port_.path() + "@" + std::to_string(options_.bitrate_bps);
}

bool SlcanBus::Command(const char* command) {
  uint8_t line[8];
  const size_t n = std::strlen(command);
  std::memcpy(line, command, n);
  line[n] = '\r';
  port_.Write(line, n + 1);
  const auto deadline = std::chrono::steady_clock::now() + options_.answer_timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    SlcanEvent event;
    std::string error;
    if (left.count() <= 0 || !NextEvent(&event, left, &error)) {
      throw CanBusError("slcan " + port_.path() + ": no answer to " + command + " within " +
                        std::to_string(options_.answer_timeout.count()) + " ms" +
                        (error.empty() ? " (is it an SLCAN adapter?)" : ": " + error));
    }
    if (event.kind == SlcanEventKind::kOk) return true;
    if (event.kind == SlcanEventKind::kError) return false;
    // Frames, transmit acks and bad lines left from before: not the answer.
  }
}

bool SlcanBus::NextEvent(SlcanEvent* event, std::chrono::milliseconds timeout, std::string* error) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    while (rx_begin_ < rx_end_) {
      if (parser_.Push(rx_[rx_begin_++], event)) return true;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() < 0) return false;
    try {
      rx_begin_ = 0;
      rx_end_ = port_.Read(rx_, sizeof(rx_), left);
    } catch (const SerialError& e) {
      *error = e.what();
      return false;
    }
    if (rx_end_ == 0) return false;
  }
}

CanResult SlcanBus::Send(const CanFrame& frame) {
  if (!IsValidCanFrame(frame)) return CanResult::Error("slcan: invalid frame (id or dlc)");
  char line[kSlcanMaxFrameChars + 1];
  const size_t n = EncodeSlcanFrame(frame, line, sizeof(line));
  try {
    port_.Write(reinterpret_cast<const uint8_t*>(line), n);
  } catch (const SerialError& e) {
    return CanResult::Error(e.what());
  }
  return CanResult::Ok();
}

CanResult SlcanBus::Receive(CanFrame* frame, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    SlcanEvent event;
    std::string error;
    if (!NextEvent(&event, left.count() > 0 ? left : std::chrono::milliseconds(0), &error)) {
      return error.empty() ? CanResult::Timeout() : CanResult::Error(error);
    }
    switch (event.kind) {
      case SlcanEventKind::kFrame:
        *frame = event.frame;
        return CanResult::Ok();
      case SlcanEventKind::kError:
        return CanResult::Error("slcan " + port_.path() +
                                ": the adapter answered BEL (it refused a frame or a command)");
      case SlcanEventKind::kOk:
      case SlcanEventKind::kTransmitted:
      case SlcanEventKind::kBadLine:
        break;  // counted in stats()
    }
  }
}

}  // namespace vsgrasp
