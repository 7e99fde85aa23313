#include "simulator/hil_faults.h"

namespace vsgrasp::sim {
namespace {

std::mt19937_64 Stream(uint64_t seed, uint32_t id) {
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), id};
  return std::mt19937_64(seq);
}

// Uniform in [0, 1) from 53 bits (portable; scenario.h Uniform01 does the same,
// but this library does not link the scenario code).
double Unit(std::mt19937_64* rng) { return static_cast<double>((*rng)() >> 11) * 0x1.0p-53; }

}  // namespace

HilWireFaults::HilWireFaults(const HilFaultConfig& config, uint64_t seed)
    : config_(config),
      request_rng_(Stream(seed, 4)),
      reply_rng_(Stream(seed, 5)),
      checksum_rng_(Stream(seed, 6)),
      garbage_rng_(Stream(seed, 7)),
      next_garbage_s_(config.arcos_garbage_period_s) {}

bool HilWireFaults::DropRequest() { return Unit(&request_rng_) < config_.drop_request_fraction; }

bool HilWireFaults::DropReply() { return Unit(&reply_rng_) < config_.drop_reply_fraction; }

bool HilWireFaults::Silent(int module_id, double now_s) const {
  for (const HilTimedModule& m : config_.silent_modules) {
    if (m.module_id == module_id && now_s >= m.time_s - 1e-9) return true;
  }
  return false;
}

bool HilWireFaults::CorruptArcosPacket() {
  return Unit(&checksum_rng_) < config_.arcos_bad_checksum_fraction;
}

void HilWireFaults::ArcosGarbage(double now_s, std::string* out) {
  if (config_.arcos_garbage_period_s <= 0 || config_.arcos_garbage_bytes <= 0) return;
  while (now_s >= next_garbage_s_ - 1e-9) {
    for (int i = 0; i < config_.arcos_garbage_bytes; ++i) {
      uint8_t b = static_cast<uint8_t>(garbage_rng_() & 0xFF);
      if (b == 0xFA) b = 0x5A;
      out->push_back(static_cast<char>(b));
    }
    next_garbage_s_ += config_.arcos_garbage_period_s;
  }
}

}  // namespace vsgrasp::sim
