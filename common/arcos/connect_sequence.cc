#include "common/arcos/connect_sequence.h"

#include "common/arcos/commands.h"
#include "common/arcos/sip.h"
#include "common/base/assert.h"

namespace vsgrasp::arcos {

namespace {

bool IsEcho(const Packet* p, std::uint8_t number) {
  return p != nullptr && p->size == 1 && p->data[0] == number;
}

}  // namespace

const char* ToString(ArcosConnector::Stage stage) {
  switch (stage) {
    case ArcosConnector::Stage::kIdle:
      return "idle";
    case ArcosConnector::Stage::kSync0:
      return "awaiting the SYNC0 echo";
    case ArcosConnector::Stage::kSync1:
      return "awaiting the SYNC1 echo";
    case ArcosConnector::Stage::kSync2:
      return "awaiting the SYNC2 reply";
    case ArcosConnector::Stage::kOpen:
      return "awaiting the first SIP after OPEN";
    case ArcosConnector::Stage::kConnected:
      return "connected";
    case ArcosConnector::Stage::kFailed:
      return "failed";
  }
  return "unknown";
}

ArcosConnector::ArcosConnector(ArcosConnectSettings settings) : settings_(settings) {
  VSGRASP_DEMAND(settings_.retry_s > 0 && settings_.max_attempts > 0);
}

void ArcosConnector::Reset() {
  stage_ = Stage::kIdle;
  attempts_ = 0;
  restart_pending_ = false;
  identity_ = RobotIdentity{};
  failure_.clear();
}

ConnectStep ArcosConnector::Waiting() const {
  ConnectStep step;
  step.state = stage_ == Stage::kConnected ? ConnectState::kConnected
               : stage_ == Stage::kFailed  ? ConnectState::kFailed
                                           : ConnectState::kConnecting;
  step.detail = stage_ == Stage::kFailed ? failure_ : ToString(stage_);
  return step;
}

ConnectStep ArcosConnector::Send(Stage stage, std::int64_t now_us) {
  stage_ = stage;
  deadline_us_ = now_us + static_cast<std::int64_t>(settings_.retry_s * 1e6);
  ConnectStep step = Waiting();
  switch (stage) {
    case Stage::kSync0:
      step.send = ToWire(EncodeSync(0));
      break;
    case Stage::kSync1:
      step.send = ToWire(EncodeSync(1));
      break;
    case Stage::kSync2:
      step.send = ToWire(EncodeSync(2));
      break;
    case Stage::kOpen:
      step.send = ToWire(EncodeOpen());
      break;
    default:
      break;
  }
  return step;
}

ConnectStep ArcosConnector::Restart(std::int64_t now_us, const char* why) {
  if (attempts_ >= settings_.max_attempts) {
    stage_ = Stage::kFailed;
    failure_ =
        std::string("no connection after ") + std::to_string(attempts_) + " attempts; last: " + why;
    return Waiting();
  }
  ++attempts_;
  return Send(Stage::kSync0, now_us);
}

ConnectStep ArcosConnector::Step(const Packet* received, std::int64_t now_us) {
  if (stage_ == Stage::kConnected || stage_ == Stage::kFailed) return Waiting();
  if (stage_ == Stage::kIdle) {
    ++attempts_;
    return Send(Stage::kSync0, now_us);
  }
  if (received != nullptr && received->size > 0) {
    const bool sip = IsSipType(received->data[0]);
    if (sip && stage_ == Stage::kOpen) {
      stage_ = Stage::kConnected;
      return Waiting();
    }
    if (sip && !restart_pending_) {
      // The robot's controller is open from an earlier client: close it, and
      // start over once it has had time to stop.
      restart_pending_ = true;
      deadline_us_ = now_us + static_cast<std::int64_t>(settings_.retry_s * 1e6);
      ConnectStep step = Waiting();
      step.detail = "closing the robot's open controller (it sends SIPs)";
      step.send = ToWire(EncodeClose());
      return step;
    }
    if (!restart_pending_) {
      if (stage_ == Stage::kSync0 && IsEcho(received, command::kSync0))
        return Send(Stage::kSync1, now_us);
      if (stage_ == Stage::kSync1 && IsEcho(received, command::kSync1))
        return Send(Stage::kSync2, now_us);
      if (stage_ == Stage::kSync2 && received->data[0] == command::kSync2) {
        RobotIdentity identity;
        if (DecodeSync2Reply(*received, &identity) == Sync2Error::kOk) identity_ = identity;
        return Send(Stage::kOpen, now_us);
      }
    }
    // Anything else (a late echo of a repeated SYNC, noise): ignored.
  }
  if (now_us >= deadline_us_) {
    if (restart_pending_) {
      restart_pending_ = false;
      return Restart(now_us, "the robot's controller was open (SIPs while syncing)");
    }
    return Restart(now_us, ToString(stage_));
  }
  return Waiting();
}

}  // namespace vsgrasp::arcos
