// What a controller cycle pays to send its messages: publishing them itself
// (encode, then lcm_publish: sendmsg to loopback multicast) against handing them
// to runtime::PublishQueue's sender thread (encode into a ring slot, and one
// futex wake when the sender sleeps). Each iteration is one cycle's sends
// (BASE_COMMAND, ARM_COMMAND with 3 modules, SERVO_STATUS) after a 2 ms pause,
// so the sender is asleep and the caches as cold as between 100 Hz cycles. On
// udpm with a port of its own and one subscribed receiver in this process, as
// the pipeline's commands have several. Wall time of the sending thread.
//
//   publish_queue_benchmark [--benchmark_repetitions=5]

#include <benchmark/benchmark.h>
#include <time.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "common/runtime/publish_queue.h"
#include "common/runtime/runtime.h"
#include "vsgrasp_lcm/arm_command_t.hpp"
#include "vsgrasp_lcm/base_command_t.hpp"
#include "vsgrasp_lcm/servo_status_t.hpp"

namespace vsgrasp::runtime {
namespace {

constexpr char kUrl[] = "udpm://239.255.76.67:30917?ttl=0";

struct Messages {
  Messages() {
    arm.num_modules = 3;
    arm.modules.resize(3);
    status.phase_name = "APPROACH";
    status.failure_reason.reserve(160);
  }
  vsgrasp_lcm::base_command_t base{};
  vsgrasp_lcm::arm_command_t arm{};
  vsgrasp_lcm::servo_status_t status{};
};

// A receiver on the bus, so that each send delivers to a member socket.
struct Receiver {
  Receiver() : lcm(kUrl) {
    for (const char* c : {"B", "A", "S"}) lcm.subscribe(c, &Receiver::Drop, this);
  }
  void Drop(const lcm::ReceiveBuffer*, const std::string&) {}
  lcm::LCM lcm;
};

void Pause(benchmark::State& state) {
  state.PauseTiming();
  const timespec ts{0, 2000000};
  nanosleep(&ts, nullptr);
  state.ResumeTiming();
}

void BM_CycleSendsInline(benchmark::State& state) {
  Receiver receiver;
  lcm::LCM lcm(kUrl);
  Messages m;
  std::vector<std::uint8_t> buffer(1 << 16);
  auto send = [&](const char* channel, const auto& msg) {
    const int n = msg.encode(buffer.data(), 0, static_cast<int>(buffer.size()));
    lcm_publish(lcm.getUnderlyingLCM(), channel, buffer.data(), static_cast<unsigned>(n));
  };
  for (auto _ : state) {
    Pause(state);
    ++m.base.seq;
    send("B", m.base);
    send("A", m.arm);
    send("S", m.status);
  }
}
BENCHMARK(BM_CycleSendsInline)->UseRealTime()->Iterations(3000);

void BM_CycleSendsThroughQueue(benchmark::State& state) {
  Receiver receiver;
  lcm::LCM lcm(kUrl);
  Messages m;
  PublishQueue q(&lcm, PublishQueue::Options{});
  const int b = q.AddChannel("B"), a = q.AddChannel("A"), s = q.AddChannel("S");
  q.Start();
  for (auto _ : state) {
    Pause(state);
    ++m.base.seq;
    q.Publish(b, m.base);
    q.Publish(a, m.arm);
    q.Publish(s, m.status);
  }
  q.Close();
  state.counters["held"] = static_cast<double>(q.counters().held);
}
BENCHMARK(BM_CycleSendsThroughQueue)->UseRealTime()->Iterations(3000);

// The queue without the wake: the sender already awake (no pause), i.e. encode
// and enqueue alone.
void BM_CycleSendsThroughQueueNoPause(benchmark::State& state) {
  Receiver receiver;
  lcm::LCM lcm(kUrl);
  Messages m;
  PublishQueue::Options o;
  o.slots = 4096;
  PublishQueue q(&lcm, o);
  const int b = q.AddChannel("B"), a = q.AddChannel("A"), s = q.AddChannel("S");
  q.Start();
  for (auto _ : state) {
    ++m.base.seq;
    q.Publish(b, m.base);
    q.Publish(a, m.arm);
    q.Publish(s, m.status);
  }
  q.Close();
  state.counters["held"] = static_cast<double>(q.counters().held);
}
BENCHMARK(BM_CycleSendsThroughQueueNoPause)->UseRealTime()->Iterations(1000);

}  // namespace
}  // namespace vsgrasp::runtime

BENCHMARK_MAIN();
