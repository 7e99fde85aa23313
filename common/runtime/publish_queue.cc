#include "common/runtime/publish_queue.h"

#include <linux/futex.h>
#include <sched.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <cstdio>
#include <stdexcept>

namespace vsgrasp::runtime {

namespace {

static_assert(sizeof(std::atomic<uint32_t>) == sizeof(uint32_t) &&
                  std::atomic<uint32_t>::is_always_lock_free,
              "the futex word is the atomic's own storage");

uint32_t RoundUpPowerOfTwo(int n) {
  uint32_t p = 1;
  while (p < static_cast<uint32_t>(n)) p <<= 1;
  return p;
}

// The futex calls on an atomic's word: wait while it still holds `expected`
// (up to `timeout_ns`), wake every waiter.
void FutexWait(std::atomic<uint32_t>* word, uint32_t expected, long timeout_ns) {
  timespec timeout{timeout_ns / 1000000000L, timeout_ns % 1000000000L};
  syscall(SYS_futex, reinterpret_cast<uint32_t*>(word), FUTEX_WAIT_PRIVATE, expected, &timeout,
          nullptr, 0);
}
void FutexWake(std::atomic<uint32_t>* word) {
  syscall(SYS_futex, reinterpret_cast<uint32_t*>(word), FUTEX_WAKE_PRIVATE, 1, nullptr, nullptr, 0);
}

int64_t MonotonicNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

// The sender sleeps at most this long without a message (a missed wake-up, or
// Close's stop request, costs no more).
constexpr long kIdleWaitNs = 50 * 1000 * 1000;

}  // namespace

PublishQueue::PublishQueue(lcm::LCM* lcm, Options options)
    : lcm_(lcm),
      slot_bytes_(options.slot_bytes),
      mask_(RoundUpPowerOfTwo(options.slots) - 1),
      log_name_(std::move(options.log_name)) {
  if (options.slots < 1 || options.slot_bytes < 1)
    throw std::invalid_argument("PublishQueue: slots and slot_bytes must be positive");
  const size_t slots = static_cast<size_t>(mask_) + 1;
  ring_bytes_.resize(slots * static_cast<size_t>(slot_bytes_));
  ring_.resize(slots);
  for (size_t i = 0; i < slots; ++i)
    ring_[i].data = ring_bytes_.data() + i * static_cast<size_t>(slot_bytes_);
}

PublishQueue::~PublishQueue() { Close(); }

int PublishQueue::AddChannel(const std::string& channel) {
  assert(!started_ && !closed_);  // the held slots are allocated here, never in a cycle
  channels_.push_back(channel);
  held_bytes_.push_back(std::make_unique<std::uint8_t[]>(static_cast<size_t>(slot_bytes_)));
  Slot held;
  held.data = held_bytes_.back().get();
  held_.push_back(held);
  held_order_.push_back(-1);
  return static_cast<int>(channels_.size()) - 1;
}

void PublishQueue::Start() {
  assert(!started_ && !closed_);
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, 256 * 1024);
  const int r = pthread_create(&sender_, &attr, &PublishQueue::SenderMain, this);
  pthread_attr_destroy(&attr);
  if (r != 0) throw std::runtime_error("PublishQueue: cannot start the sender thread");
  started_ = true;
}

void* PublishQueue::SenderMain(void* self) {
  static_cast<PublishQueue*>(self)->SenderLoop();
  return nullptr;
}

PublishQueue::Slot* PublishQueue::FreeRingSlot() {
  const uint32_t head = head_.load(std::memory_order_relaxed);  // ours
  const uint32_t tail = tail_.load(std::memory_order_acquire);  // the slot is free once read
  if (head - tail > mask_) return nullptr;
  return &ring_[head & mask_];
}

void PublishQueue::Commit() {
  // seq_cst on both sides of the wake-up (here: store head, load waiting; the
  // sender: store waiting, load head): one of the two sees the other's store,
  // so the sender never sleeps on a message it missed. The futex call happens
  // only when the sender is (about to be) asleep: once per burst of messages.
  head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_seq_cst);
  if (sender_waiting_.load(std::memory_order_seq_cst) != 0) Wake();
}

void PublishQueue::Wake() { FutexWake(&head_); }

void PublishQueue::FlushHeld() {
  if (held_count_ == 0) return;
  int moved = 0;
  while (moved < held_count_) {
    Slot* slot = FreeRingSlot();
    if (slot == nullptr) break;
    Slot& held = held_[static_cast<size_t>(held_order_[static_cast<size_t>(moved)])];
    std::memcpy(slot->data, held.data, static_cast<size_t>(held.size));
    slot->size = held.size;
    slot->channel = held.channel;
    held.channel = -1;
    Commit();
    ++moved;
  }
  for (int i = moved; i < held_count_; ++i)
    held_order_[static_cast<size_t>(i - moved)] = held_order_[static_cast<size_t>(i)];
  held_count_ -= moved;
}

void PublishQueue::Flush() {
  FlushHeld();
  if (started_ && sender_waiting_.load(std::memory_order_seq_cst) != 0) Wake();
}

void PublishQueue::PublishSlot(const Slot& slot) {
  // The C call: lcm::LCM::publish takes the channel as a std::string.
  const int r =
      lcm_publish(lcm_->getUnderlyingLCM(), channels_[static_cast<size_t>(slot.channel)].c_str(),
                  slot.data, static_cast<unsigned>(slot.size));
  published_.fetch_add(1, std::memory_order_relaxed);
  if (r != 0) failed_.fetch_add(1, std::memory_order_relaxed);
}

void PublishQueue::LogOverflow(int64_t* logged_held, int64_t* last_log_ns) {
  if (log_name_.empty()) return;
  const int64_t held = held_total_.load(std::memory_order_relaxed);
  if (held == *logged_held) return;
  const int64_t now = MonotonicNs();
  if (*logged_held != 0 && now - *last_log_ns < 1000000000) return;
  std::fprintf(stderr,
               "%s: publish queue full (%u slots): %lld messages held so far, %lld superseded by a "
               "newer one on their channel (the newest of every channel is sent)\n",
               log_name_.c_str(), mask_ + 1, static_cast<long long>(held),
               static_cast<long long>(superseded_.load(std::memory_order_relaxed)));
  *logged_held = held;
  *last_log_ns = now;
}

void PublishQueue::SenderLoop() {
  // Below the producer: it sends while the loop sleeps and never delays a cycle.
  int policy = 0;
  sched_param sp{};
  pthread_getschedparam(pthread_self(), &policy, &sp);
  if ((policy == SCHED_FIFO || policy == SCHED_RR) && sp.sched_priority > 1) {
    sp.sched_priority -= 1;
    pthread_setschedparam(pthread_self(), policy, &sp);
    pthread_getschedparam(pthread_self(), &policy, &sp);
  }
  sender_policy_.store(policy);
  sender_priority_.store(sp.sched_priority);
  pthread_setname_np(pthread_self(), "lcm-sender");

  int64_t logged_held = 0, last_log_ns = 0;
  for (;;) {
    const uint32_t tail = tail_.load(std::memory_order_relaxed);  // ours
    if (head_.load(std::memory_order_acquire) != tail) {
      PublishSlot(ring_[tail & mask_]);
      tail_.store(tail + 1, std::memory_order_release);
      continue;
    }
    LogOverflow(&logged_held, &last_log_ns);
    if (stop_.load(std::memory_order_acquire)) break;  // only once the ring is empty
    sender_waiting_.store(1, std::memory_order_seq_cst);
    if (head_.load(std::memory_order_seq_cst) == tail && !stop_.load(std::memory_order_seq_cst))
      FutexWait(&head_, tail, kIdleWaitNs);
    sender_waiting_.store(0, std::memory_order_relaxed);
  }
}

void PublishQueue::Close() {
  if (closed_) return;
  if (!started_) {
    // No sender: publish what is queued from here, in order.
    for (;;) {
      const uint32_t tail = tail_.load(std::memory_order_relaxed);
      if (head_.load(std::memory_order_relaxed) == tail) {
        if (held_count_ == 0) break;
        FlushHeld();
        continue;
      }
      PublishSlot(ring_[tail & mask_]);
      tail_.store(tail + 1, std::memory_order_release);
    }
    closed_ = true;
    return;
  }
  while (held_count_ > 0) {
    FlushHeld();
    Wake();
    if (held_count_ > 0) usleep(1000);
  }
  stop_.store(true, std::memory_order_seq_cst);
  Wake();
  pthread_join(sender_, nullptr);
  closed_ = true;
}

PublishQueue::Counters PublishQueue::counters() const {
  Counters c;
  c.enqueued = enqueued_.load(std::memory_order_relaxed);
  c.published = published_.load(std::memory_order_relaxed);
  c.failed = failed_.load(std::memory_order_relaxed);
  c.held = held_total_.load(std::memory_order_relaxed);
  c.superseded = superseded_.load(std::memory_order_relaxed);
  c.too_large = too_large_.load(std::memory_order_relaxed);
  return c;
}

int PublishQueue::pending() const {
  return static_cast<int>(head_.load(std::memory_order_acquire) -
                          tail_.load(std::memory_order_acquire)) +
         held_count_;
}

}  // namespace vsgrasp::runtime
