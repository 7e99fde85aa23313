#pragma once

// PublishQueue: a fixed-rate loop hands its LCM messages to a sender thread,
// so the loop's cycle does neither the system call nor a heap allocation.
//
// lcm_publish on udpm is a sendmsg to loopback multicast that delivers the
// datagram to every member of the group inside the sending call; on a loaded
// machine that call is most of a controller cycle (tools/latency/README.md,
// "The controller's cycle"). Here the cycle encodes each message straight into
// a preallocated slot of a single-producer single-consumer ring (lock-free: two
// atomic indices) and the sender thread, woken by a futex only when it sleeps,
// publishes the slots in order.
//
// Order: messages leave in the order they were enqueued, on every channel and
// across channels, as long as the ring has room.
//
// A full ring (the sender starved of the CPU for a ring's worth of messages):
// nothing blocks and nothing is lost silently. The message waits in a slot of
// its own channel held by the producer ("held"), and a newer message on that
// channel replaces it there: the newest message of every channel always gets
// out, older ones of the same channel are dropped and counted ("superseded"),
// which is what a command stream wants (a driver obeys the newest command; an
// e-stop's zero command is the newest until a newer one follows it). Held
// messages go into the ring, oldest held channel first, at the next Publish or
// Flush that finds room; while any is held, every new message is held too, so
// a channel's messages never overtake one another. Across channels the order
// is then the order in which they were first held, not strictly the enqueue
// order: a process whose protocol needs a cross-channel order (the simulator's
// lockstep: commands before SIM_CLOCK_ACK) publishes synchronously instead
// (the controller does on the simulated clock).
//
// Threads: Publish, Flush and Close from one thread (the producer); the sender
// thread is the only consumer. Counters may be read from any thread.

#include <pthread.h>

#include <atomic>
#include <cassert>
#include <cstdint>
#include <cstring>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <vector>

namespace vsgrasp::runtime {

class PublishQueue {
 public:
  struct Options {
    int slots = 64;         ///< ring capacity, rounded up to a power of two
    int slot_bytes = 4096;  ///< the largest encoded message, bytes
    /// When not empty, the sender thread logs a full ring on stderr as
    /// "<log_name>: publish queue full: ...", at most once a second.
    std::string log_name;
  };
  struct Counters {
    int64_t enqueued = 0;   ///< messages accepted by Publish
    int64_t published = 0;  ///< messages the sender handed to LCM
    int64_t failed = 0;     ///< of those, lcm_publish returned an error
    int64_t held = 0;       ///< messages that found the ring full and waited in a held slot
    int64_t superseded =
        0;                  ///< held messages replaced by a newer one on their channel (never sent)
    int64_t too_large = 0;  ///< messages larger than slot_bytes or failing to encode (not sent)
  };

  /// Publishes on `lcm` (borrowed; only the sender thread uses it once Start ran,
  /// so it may be an lcm::LCM of its own, or one another thread handles on:
  /// LCM's publish is thread-safe).
  PublishQueue(lcm::LCM* lcm, Options options);
  ~PublishQueue();  ///< Close()
  PublishQueue(const PublishQueue&) = delete;
  PublishQueue& operator=(const PublishQueue&) = delete;

  /// Registers a channel before Start; returns its id for Publish.
  int AddChannel(const std::string& channel);

  /// Starts the sender thread (a 256 KiB stack, so that mlockall(MCL_FUTURE)
  /// locks little). When the calling thread runs SCHED_FIFO or
  /// SCHED_RR at priority p, the sender runs at the same policy at p - 1 (at
  /// least 1): below the loop, so it sends while the loop sleeps, above the
  /// normal-priority work on the machine. Otherwise it runs like the caller.
  void Start();

  /// Encodes `msg` (an lcm-gen type) into the ring, or into the channel's held
  /// slot when the ring is full. Never blocks, never allocates. Returns false
  /// only when the message does not fit a slot (counted in too_large).
  template <typename Msg>
  bool Publish(int channel_id, const Msg& msg) {
    // Sized first, so that a message too large never half-overwrites a held one.
    return Put(channel_id, msg.getEncodedSize(), [&msg](std::uint8_t* buffer, int capacity) {
      return msg.encode(buffer, 0, capacity);
    });
  }
  /// The same with bytes already encoded.
  bool PublishRaw(int channel_id, const void* data, int size) {
    return Put(channel_id, size, [data, size](std::uint8_t* buffer, int) {
      std::memcpy(buffer, data, static_cast<size_t>(size));
      return size;
    });
  }

  /// Moves held messages into the ring as far as it has room, and wakes the
  /// sender. Publish does it too; call it when a cycle publishes nothing.
  void Flush();

  /// Moves every held message out, waits until the sender has published
  /// everything, and stops it. Blocks (at shutdown only). Idempotent. Without
  /// Start, publishes what is queued from the calling thread. Publish after
  /// Close is a developer error (asserted).
  void Close();

  Counters counters() const;
  /// Messages in the ring not yet published, plus held ones (producer thread).
  int pending() const;
  /// The sender thread's scheduling: policy (SCHED_*) and priority, once started.
  int sender_policy() const { return sender_policy_.load(); }
  int sender_priority() const { return sender_priority_.load(); }

 private:
  struct Slot {
    int channel = -1;
    int size = 0;
    std::uint8_t* data = nullptr;
  };

  template <typename Encode>
  bool Put(int channel_id, int size, Encode encode) {
    assert(!closed_ && channel_id >= 0 && channel_id < static_cast<int>(held_.size()));
    if (size <= 0 || size > slot_bytes_) {
      too_large_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    FlushHeld();
    // While any message is held, this one is held too, even when the sender
    // freed a slot since FlushHeld looked: it must not overtake its channel's.
    Slot* slot = held_count_ == 0 ? FreeRingSlot() : nullptr;
    const bool to_ring = slot != nullptr;
    if (!to_ring) {
      slot = &held_[static_cast<size_t>(channel_id)];
      if (slot->channel >= 0) {
        superseded_.fetch_add(1, std::memory_order_relaxed);
      } else {
        held_order_[held_count_++] = channel_id;
      }
      held_total_.fetch_add(1, std::memory_order_relaxed);
    }
    slot->size = encode(slot->data, slot_bytes_);
    slot->channel = channel_id;
    enqueued_.fetch_add(1, std::memory_order_relaxed);
    if (to_ring) Commit();
    return true;
  }

  Slot* FreeRingSlot();
  void Commit();  // publishes the slot FreeRingSlot returned, wakes the sender
  void FlushHeld();
  void Wake();
  void SenderLoop();
  void PublishSlot(const Slot& slot);
  void LogOverflow(int64_t* logged_held, int64_t* last_log_ns);
  static void* SenderMain(void* self);

  lcm::LCM* lcm_;
  const int slot_bytes_;
  const uint32_t mask_;
  const std::string log_name_;
  std::vector<std::uint8_t> ring_bytes_;  // the ring's slots, one allocation
  std::vector<Slot> ring_;
  std::vector<std::unique_ptr<std::uint8_t[]>> held_bytes_;
  std::vector<Slot> held_;       // one per channel, producer-only
  std::vector<int> held_order_;  // channels held, oldest first (producer-only)
  int held_count_ = 0;
  std::vector<std::string> channels_;

  // The producer writes head_, the sender tail_; both count messages (wrapping).
  alignas(64) std::atomic<uint32_t> head_{0};
  alignas(64) std::atomic<uint32_t> tail_{0};
  alignas(64) std::atomic<uint32_t> sender_waiting_{0};
  std::atomic<bool> stop_{false};

  std::atomic<int64_t> enqueued_{0}, published_{0}, failed_{0}, held_total_{0}, superseded_{0},
      too_large_{0};
  std::atomic<int> sender_policy_{-1}, sender_priority_{-1};
  pthread_t sender_{};
  bool started_ = false, closed_ = false;
};

}  // namespace vsgrasp::runtime
