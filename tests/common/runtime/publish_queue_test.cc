// runtime::PublishQueue on an in-process LCM (memq://): order, the full ring's
// policy (held, superseded, the newest of every channel sent), too-large
// messages, the sender's priority, and a producer outrunning its sender.

#include "common/runtime/publish_queue.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <cstdlib>
#include <map>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/runtime/runtime.h"
#include "vsgrasp_lcm/base_command_t.hpp"

namespace vsgrasp::runtime {
namespace {

using vsgrasp_lcm::base_command_t;

// Every message received, as (channel, seq), in arrival order.
struct Received {
  void Handle(const lcm::ReceiveBuffer*, const std::string& channel, const base_command_t* m) {
    got.emplace_back(channel, m->seq);
  }
  std::vector<std::pair<std::string, int64_t>> got;
};

class PublishQueueTest : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("LCM_DEFAULT_URL", "memq://", 1);
    lcm_ = OpenLcm();
    for (const char* c : {"A", "B", "C"}) lcm_->subscribe(c, &Received::Handle, &received_);
  }
  // Everything the queue published (memq keeps it until handled here).
  void Receive() { DrainLcm(*lcm_); }
  static base_command_t Msg(int64_t seq) {
    base_command_t m{};
    m.seq = seq;
    return m;
  }
  std::unique_ptr<lcm::LCM> lcm_;
  Received received_;
};

TEST_F(PublishQueueTest, TheSenderPublishesEverythingInEnqueueOrder) {
  PublishQueue::Options o;
  o.slots = 1024;  // room for all: no holding, so the order is exact
  PublishQueue q(lcm_.get(), o);
  const int ids[3] = {q.AddChannel("A"), q.AddChannel("B"), q.AddChannel("C")};
  q.Start();
  std::vector<std::pair<std::string, int64_t>> sent;
  for (int i = 0; i < 900; ++i) {
    const int c = (i * 7) % 3;
    ASSERT_TRUE(q.Publish(ids[c], Msg(i)));
    sent.emplace_back(std::string(1, static_cast<char>('A' + c)), i);
  }
  q.Close();
  Receive();
  EXPECT_EQ(received_.got, sent);
  const PublishQueue::Counters k = q.counters();
  EXPECT_EQ(k.enqueued, 900);
  EXPECT_EQ(k.published, 900);
  EXPECT_EQ(k.failed, 0);
  EXPECT_EQ(k.held, 0);
  EXPECT_EQ(k.superseded, 0);
}

// Without Start nothing drains the ring, so it fills deterministically; Close
// then publishes from the calling thread what the sender would have.
TEST_F(PublishQueueTest, AFullRingHoldsTheNewestOfEachChannelAndCountsTheRest) {
  PublishQueue::Options o;
  o.slots = 4;
  PublishQueue q(lcm_.get(), o);
  const int a = q.AddChannel("A"), b = q.AddChannel("B"), c = q.AddChannel("C");
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(q.Publish(a, Msg(i)));  // the ring: A0..A3
  EXPECT_EQ(q.counters().held, 0);
  // Full: B4 held first, then A5..A7 (each replacing the previous A), B8 replaces B4.
  ASSERT_TRUE(q.Publish(b, Msg(4)));
  for (int i = 5; i < 8; ++i) ASSERT_TRUE(q.Publish(a, Msg(i)));
  ASSERT_TRUE(q.Publish(b, Msg(8)));
  EXPECT_EQ(q.pending(), 4 + 2);
  PublishQueue::Counters k = q.counters();
  EXPECT_EQ(k.enqueued, 9);
  EXPECT_EQ(k.held, 5);        // B4, A5, A6, A7, B8
  EXPECT_EQ(k.superseded, 3);  // A5, A6 by A7; B4 by B8
  q.Close();
  Receive();
  const std::vector<std::pair<std::string, int64_t>> expected = {
      {"A", 0}, {"A", 1}, {"A", 2}, {"A", 3}, {"B", 8}, {"A", 7}};  // held: in first-held order
  EXPECT_EQ(received_.got, expected);
  k = q.counters();
  EXPECT_EQ(k.published, 6);
  EXPECT_EQ(k.published, k.enqueued - k.superseded);  // nothing lost but the superseded
  // A channel never held (C) is untouched; the counters say nothing about it.
  (void)c;
}

TEST_F(PublishQueueTest, HeldMessagesKeepTheirChannelsOrderWhenTheRingFreesUp) {
  PublishQueue::Options o;
  o.slots = 2;
  PublishQueue q(lcm_.get(), o);
  const int a = q.AddChannel("A"), b = q.AddChannel("B");
  ASSERT_TRUE(q.Publish(a, Msg(0)));
  ASSERT_TRUE(q.Publish(a, Msg(1)));
  ASSERT_TRUE(q.Publish(b, Msg(2)));  // held
  ASSERT_TRUE(q.Publish(a, Msg(3)));  // held
  q.Close();                          // as a sender would: ring, then held in order
  Receive();
  const std::vector<std::pair<std::string, int64_t>> expected = {
      {"A", 0}, {"A", 1}, {"B", 2}, {"A", 3}};
  EXPECT_EQ(received_.got, expected);
  EXPECT_EQ(q.counters().superseded, 0);
}

TEST_F(PublishQueueTest, AMessageLargerThanASlotIsRefusedAndCountedNeverHalfWritten) {
  PublishQueue::Options o;
  o.slots = 1;
  o.slot_bytes = 40;  // base_command_t encodes to 8 (hash) + 41 bytes
  PublishQueue q(lcm_.get(), o);
  const int a = q.AddChannel("A");
  EXPECT_FALSE(q.Publish(a, Msg(1)));
  const unsigned char small[4] = {1, 2, 3, 4};
  EXPECT_TRUE(q.PublishRaw(a, small, 4));
  EXPECT_TRUE(q.PublishRaw(a, small, 3));  // held (one slot)
  EXPECT_FALSE(q.Publish(a, Msg(2)));      // too large: the held 3 bytes stay intact
  const PublishQueue::Counters k = q.counters();
  EXPECT_EQ(k.too_large, 2);
  EXPECT_EQ(k.enqueued, 2);
  EXPECT_EQ(k.held, 1);
  EXPECT_EQ(k.superseded, 0);
  q.Close();
  EXPECT_EQ(q.counters().published, 2);
}

// The producer publishes as fast as it can into a small ring, so the sender falls
// behind and messages are held and superseded at random points. Whatever the
// interleaving: per channel the order is kept, the last message of every channel
// arrives, and only superseded messages are missing.
TEST_F(PublishQueueTest, AProducerOutrunningItsSenderLosesOnlySupersededMessages) {
  PublishQueue::Options o;
  o.slots = 8;
  PublishQueue q(lcm_.get(), o);
  const int ids[3] = {q.AddChannel("A"), q.AddChannel("B"), q.AddChannel("C")};
  q.Start();
  constexpr int kMessages = 30000;
  std::map<std::string, int64_t> last_sent;
  for (int i = 0; i < kMessages; ++i) {
    const int c = (i % 5 == 0) ? 2 : i % 2;  // C rarer than A and B
    ASSERT_TRUE(q.Publish(ids[c], Msg(i)));
    last_sent[std::string(1, static_cast<char>('A' + c))] = i;
  }
  q.Close();
  Receive();
  const PublishQueue::Counters k = q.counters();
  EXPECT_EQ(k.enqueued, kMessages);
  EXPECT_EQ(k.published, kMessages - k.superseded);
  EXPECT_EQ(static_cast<int64_t>(received_.got.size()), k.published);
  EXPECT_EQ(k.failed, 0);
  std::map<std::string, int64_t> last_received;
  for (const auto& [channel, seq] : received_.got) {
    auto it = last_received.find(channel);
    if (it != last_received.end()) {
      EXPECT_LT(it->second, seq) << channel;
    }
    last_received[channel] = seq;
  }
  EXPECT_EQ(last_received, last_sent);
  std::printf("30000 messages into 8 slots: %lld held, %lld superseded\n",
              static_cast<long long>(k.held), static_cast<long long>(k.superseded));
}

TEST_F(PublishQueueTest, TheSenderRunsOnePriorityBelowARealTimeCaller) {
  // Needs SCHED_FIFO, which the controller gets "when allowed"; tried in a thread
  // of its own so the test's thread keeps its policy.
  int policy = -1, priority = -1;
  bool fifo = false;
  std::thread t([&] {
    sched_param sp{};
    sp.sched_priority = 20;
    fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
    PublishQueue q(lcm_.get(), PublishQueue::Options{});
    q.AddChannel("A");
    q.Start();
    while (q.sender_priority() < 0) std::this_thread::yield();
    policy = q.sender_policy();
    priority = q.sender_priority();
    q.Close();
  });
  t.join();
  if (fifo) {
    EXPECT_EQ(policy, SCHED_FIFO);
    EXPECT_EQ(priority, 19);
  } else {
    EXPECT_EQ(policy, SCHED_OTHER);  // like the caller
    EXPECT_EQ(priority, 0);
    std::printf("SCHED_FIFO not allowed here: checked the normal-priority case only\n");
  }
}

}  // namespace
}  // namespace vsgrasp::runtime
