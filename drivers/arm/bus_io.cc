#include "drivers/arm/bus_io.h"

#include <algorithm>
#include <chrono>
#include <map>

#include "common/m5/host_codec.h"

namespace vsgrasp::arm_driver {
namespace {
using Steady = std::chrono::steady_clock;
int64_t Us(Steady::time_point t) {
  return std::chrono::duration_cast<std::chrono::microseconds>(t.time_since_epoch()).count();
}
}  // namespace

std::vector<ModuleInfo> RunStartup(CanBus* bus, const std::vector<int>& ids, double timeout_s,
                                   double retry_s, std::vector<int>* unhomed) {
  Startup startup(ids, timeout_s, retry_s);
  std::vector<CanFrame> out;
  while (startup.status() == Startup::Status::kRunning) {
    out.clear();
    startup.Poll(Us(Steady::now()), &out);
    for (const CanFrame& f : out) {
      const CanResult r = bus->Send(f);
      if (!r.ok()) throw StartupError("cannot send on " + bus->Describe() + ": " + r.message);
    }
    CanFrame frame;
    const CanResult r = bus->Receive(&frame, std::chrono::milliseconds(5));
    if (r.ok()) startup.OnFrame(frame);
  }
  if (startup.status() == Startup::Status::kFailed) throw StartupError(startup.error());
  if (unhomed != nullptr) *unhomed = startup.unhomed();
  return startup.modules();
}

std::vector<ProbedModule> ProbeModules(CanBus* bus, double listen_s) {
  for (int id = m5::kMinModuleId; id <= m5::kMaxModuleId; ++id) {
    const CanResult r = bus->Send(m5::EncodeGetExtended(id, m5::Parameter::kDefVersion));
    if (!r.ok()) throw StartupError("cannot send on " + bus->Describe() + ": " + r.message);
  }
  std::map<int, uint16_t> found;
  const auto deadline =
      Steady::now() + std::chrono::microseconds(static_cast<int64_t>(listen_s * 1e6));
  while (Steady::now() < deadline) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Steady::now());
    CanFrame frame;
    if (!bus->Receive(&frame, std::max(left, std::chrono::milliseconds(0))).ok()) continue;
    const m5::ReplyResult r = m5::ParseReply(frame);
    if (r.ok() && r.reply.kind == m5::ReplyKind::kGetExtended &&
        r.reply.parameter == m5::Parameter::kDefVersion) {
      found[r.reply.module_id] = static_cast<uint16_t>(r.reply.value_uint32);
    }
  }
  std::vector<ProbedModule> modules;
  for (const auto& [id, version] : found) modules.push_back({id, version});
  return modules;
}

}  // namespace vsgrasp::arm_driver
