#include "tools/estop/estop_sender.h"

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/base/assert.h"
#include "common/runtime/runtime.h"
#include "lcmtypes/channels.h"

namespace vsgrasp::estop {

vsgrasp_lcm::estop_t MakeEstop(const EstopRequest& request, std::int64_t utime) {
  vsgrasp_lcm::estop_t msg{};
  msg.utime = utime;
  msg.engaged = request.engaged;
  msg.source = kSource;
  msg.reason = !request.reason.empty() ? request.reason
               : request.engaged       ? "engaged from the command line"
                                       : "released from the command line";
  return msg;
}

vsgrasp_lcm::estop_t SendEstop(lcm::LCM* lcm, const EstopRequest& request) {
  VSGRASP_DEMAND(lcm != nullptr && request.copies >= 1 && request.spread_s >= 0);
  const vsgrasp_lcm::estop_t msg = MakeEstop(request, runtime::WallUtime());
  const auto gap = std::chrono::duration<double>(
      request.copies > 1 ? request.spread_s / (request.copies - 1) : 0.0);
  for (int i = 0; i < request.copies; ++i) {
    if (i > 0) std::this_thread::sleep_for(gap);
    lcm->publish(channels::kEstop, &msg);
  }
  return msg;
}

std::string EstopJson(const vsgrasp_lcm::estop_t& sent, const EstopRequest& request) {
  nlohmann::ordered_json j;
  j["channel"] = channels::kEstop;
  j["engaged"] = static_cast<bool>(sent.engaged);
  j["source"] = sent.source;
  j["reason"] = sent.reason;
  j["utime"] = sent.utime;
  j["copies"] = request.copies;
  j["spread_s"] = request.spread_s;
  return j.dump();
}

}  // namespace vsgrasp::estop
