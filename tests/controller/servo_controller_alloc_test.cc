// ServoController::Step allocates nothing on the heap: global operator new is
// counted while Step runs, over a whole closed-loop task and the failure paths
// that format reasons.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "tests/controller/plant.h"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

// Replacing the global allocation functions with malloc/free is what the
// standard allows; GCC cannot see that new and delete here pair up.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace vsgrasp {
namespace {

long RunCountingStep(test::Loop* loop, int max_cycles) {
  long allocations = 0;
  for (int i = 0; i < max_cycles; ++i) {
    loop->plant.Integrate(loop->out, loop->dt);
    loop->plant.FillInputs(&loop->in);
    if (loop->have_task) {
      loop->in.task = loop->task;
      loop->have_task = false;
    }
    g_allocations = 0;
    g_counting = true;
    loop->out = loop->controller.Step(loop->in);
    g_counting = false;
    allocations += g_allocations.load();
    const Phase p = loop->controller.phase();
    if (p == Phase::kDone || p == Phase::kFailed) break;
  }
  return allocations;
}

TEST(ServoControllerAllocationTest, StepNeverAllocatesOverAWholeTask) {
  test::Loop loop{ServoConfig{}};
  loop.plant.objects.push_back(test::MakeObject("Bx", '1', 150.0, 20.0, 10.0));
  loop.plant.Start();
  loop.Send(test::FetchTask("Bx", '1', -50, 0, M_PI));
  EXPECT_EQ(RunCountingStep(&loop, 30000), 0);
  EXPECT_EQ(loop.controller.phase(), Phase::kDone) << loop.out.status.failure_reason;
}

TEST(ServoControllerAllocationTest, FailurePathsDoNotAllocate) {
  test::Loop loop{ServoConfig{}};
  loop.plant.objects.push_back(test::MakeObject("Bx", '1', 150.0, 20.0, 10.0));
  loop.plant.Start();
  loop.Send(test::FetchTask("Bxy", '1'));  // malformed
  EXPECT_EQ(RunCountingStep(&loop, 10), 0);
  loop.Send(test::FetchTask("Bx", '1'));
  RunCountingStep(&loop, 1000);
  loop.plant.state[0] |= 1;  // module error
  EXPECT_EQ(RunCountingStep(&loop, 10), 0);
  EXPECT_EQ(loop.controller.phase(), Phase::kFailed);
}

}  // namespace
}  // namespace vsgrasp
