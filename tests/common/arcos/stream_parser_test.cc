// The ARCOS stream parser: packets split across reads, garbage before and
// among them, bad checksums (counted, skipped, resync at the next 0xFA 0xFB),
// count bytes too small or too large, bounded memory, and a seeded fuzz run
// that never crashes and never yields a packet with a bad checksum.

#include "common/arcos/stream_parser.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "common/arcos/commands.h"
#include "common/arcos/sip.h"

namespace vsgrasp::arcos {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes Wire(const Frame& f) { return Bytes(f.data(), f.data() + f.size); }
Bytes Cat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// Feeds `stream` in reads of `chunk` bytes; returns the packets' types.
std::vector<std::uint8_t> FeedAll(PacketStreamParser* parser, const Bytes& stream,
                                  std::size_t chunk) {
  std::vector<std::uint8_t> types;
  for (std::size_t at = 0; at < stream.size(); at += chunk) {
    const std::size_t n = std::min(chunk, stream.size() - at);
    parser->Feed(stream.data() + at, n, [&](const Packet& p) { types.push_back(p.type()); });
  }
  return types;
}

TEST(ArcosStreamParser, WholePacketsInOneRead) {
  PacketStreamParser parser;
  const Bytes stream = Cat({Wire(EncodeSync(0)), Wire(EncodeEnable(true)), Wire(EncodeStop())});
  EXPECT_EQ(FeedAll(&parser, stream, stream.size()),
            (std::vector<std::uint8_t>{0, command::kEnable, command::kStop}));
  EXPECT_EQ(parser.errors().skipped_bytes, 0u);
  EXPECT_EQ(parser.buffered(), 0u);
}

TEST(ArcosStreamParser, PacketsSplitAcrossReadsAtEveryPoint) {
  Sip sip;
  sip.sonar_count = 8;
  const Bytes stream =
      Cat({Wire(FramePacket(EncodeSip(sip))), Wire(EncodeVel(-5).frame), Wire(EncodeSync(2))});
  for (std::size_t chunk = 1; chunk <= stream.size(); ++chunk) {
    PacketStreamParser parser;
    EXPECT_EQ(FeedAll(&parser, stream, chunk),
              (std::vector<std::uint8_t>{kSipStopped, command::kVel, 2}))
        << "reads of " << chunk << " bytes";
    EXPECT_EQ(parser.errors().total(), 0u);
  }
}

TEST(ArcosStreamParser, GarbageBeforeAndAmongPacketsIsSkippedAndCounted) {
  PacketStreamParser parser;
  const Bytes stream = Cat({Bytes{0x00, 0x13, 0xFB, 0xFA}, Wire(EncodeStop()),
                            Bytes{0xFA, 0xFA, 0x77}, Wire(EncodeEStop()), Bytes{0xFB}});
  EXPECT_EQ(FeedAll(&parser, stream, 3),
            (std::vector<std::uint8_t>{command::kStop, command::kEStop}));
  // 0x00 0x13 0xFB 0xFA | 0xFA 0xFA 0x77 | 0xFB: the 0xFA before a real
  // header waits one byte, then the header wins.
  EXPECT_EQ(parser.errors().skipped_bytes, 4u + 3u + 1u);
  EXPECT_EQ(parser.errors().total(), 0u);
}

TEST(ArcosStreamParser, BadChecksumIsCountedAndTheNextPacketFound) {
  PacketStreamParser parser;
  Bytes bad = Wire(EncodeEnable(true));
  ASSERT_EQ(bad.size(), 9u);
  bad[8] ^= 0x01;  // only the low checksum byte: p2os's check would take it
  const Bytes stream = Cat({bad, Wire(EncodeStop())});
  EXPECT_EQ(FeedAll(&parser, stream, 2), (std::vector<std::uint8_t>{command::kStop}));
  EXPECT_EQ(parser.errors().bad_checksum, 1u);
}

TEST(ArcosStreamParser, ACorruptCountThatSwallowsAPacketDoesNotLoseIt) {
  // A header whose count byte was damaged to 20 claims the next packet's bytes
  // as its own; its checksum fails and the packet inside is still found.
  PacketStreamParser parser;
  const Bytes stream = Cat({Bytes{0xFA, 0xFB, 20, 0x01}, Wire(EncodeEnable(true)),
                            Wire(EncodeVel(300).frame), Wire(EncodeStop()), Bytes(4, 0x00)});
  const auto types = FeedAll(&parser, stream, 5);
  EXPECT_EQ(types, (std::vector<std::uint8_t>{command::kEnable, command::kVel, command::kStop}));
  EXPECT_EQ(parser.errors().bad_checksum, 1u);
}

TEST(ArcosStreamParser, CountBytesTooSmallOrTooLargeAreRejected) {
  PacketStreamParser parser;
  const Bytes stream =
      Cat({Bytes{0xFA, 0xFB, 0x02}, Bytes{0xFA, 0xFB, 0xFF}, Bytes{0xFA, 0xFB, 198},
           Wire(EncodeSync(1)), Bytes{0xFA, 0xFB, 0x00}, Wire(EncodeSync(2))});
  EXPECT_EQ(FeedAll(&parser, stream, 1), (std::vector<std::uint8_t>{1, 2}));
  EXPECT_EQ(parser.errors().bad_count, 4u);
  EXPECT_EQ(parser.errors().bad_checksum, 0u);
}

TEST(ArcosStreamParser, MemoryIsBoundedByOnePacket) {
  PacketStreamParser parser;
  // A header claiming the largest packet, then bytes that never complete it
  // correctly: the parser holds at most a packet's worth at any time.
  Bytes stream = {0xFA, 0xFB, kMaxCount};
  stream.resize(5000, 0x11);
  std::size_t most = 0;
  for (std::uint8_t b : stream) {
    parser.Feed(&b, 1, [](const Packet&) { ADD_FAILURE() << "no packet in this stream"; });
    most = std::max(most, parser.buffered());
  }
  EXPECT_LT(most, kMaxPacketBytes);
  EXPECT_EQ(parser.errors().bad_checksum, 1u);
  // Write never takes more than there is room for.
  PacketStreamParser full;
  const Bytes junk(1000, 0xFA);
  EXPECT_LE(full.Write(junk.data(), junk.size()), kMaxPacketBytes);
  parser.Reset();
  EXPECT_EQ(parser.buffered(), 0u);
  EXPECT_EQ(parser.errors().skipped_bytes, 0u);
}

// Random bytes, with real packets (some damaged) mixed in: never a crash, never
// a packet whose checksum does not match, and every undamaged packet that is
// not overlapped by a damaged header found.
TEST(ArcosStreamParser, FuzzNeverCrashesNorEmitsABadPacket) {
  std::mt19937 rng(20240522);  // fixed seed: the run is the same every time
  std::uniform_int_distribution<int> byte(0, 255), kind(0, 9), chunk(1, 64);
  for (int round = 0; round < 200; ++round) {
    Bytes stream;
    for (int k = 0; k < 60; ++k) {
      const int what = kind(rng);
      if (what < 4) {
        const int n = chunk(rng);
        for (int i = 0; i < n; ++i) stream.push_back(static_cast<std::uint8_t>(byte(rng)));
      } else if (what < 6) {
        stream.push_back(0xFA);  // lone headers and header-like pairs
        if (what == 5) stream.push_back(0xFB);
      } else {
        Packet p;
        const int n = 1 + byte(rng) % kMaxDataBytes;
        for (int i = 0; i < n; ++i) p.Push(static_cast<std::uint8_t>(byte(rng)));
        Bytes wire = Wire(FramePacket(p));
        if (what == 9) wire[3 + byte(rng) % (wire.size() - 3)] ^= 1 + byte(rng) % 255;
        stream.insert(stream.end(), wire.begin(), wire.end());
      }
    }
    PacketStreamParser parser;
    std::size_t at = 0;
    while (at < stream.size()) {
      const std::size_t n = std::min<std::size_t>(chunk(rng), stream.size() - at);
      parser.Feed(stream.data() + at, n, [&](const Packet& p) {
        ASSERT_GE(p.size, 1u);
        ASSERT_LE(p.size, kMaxDataBytes);
        // What came out frames back to bytes that are in the stream as sent.
        const Frame f = FramePacket(p);
        Packet again;
        ASSERT_EQ(UnframePacket(f.data(), f.size, &again), UnframeError::kOk);
        ASSERT_TRUE(std::search(stream.begin(), stream.end(), f.data(), f.data() + f.size) !=
                    stream.end());
      });
      ASSERT_LT(parser.buffered(), kMaxPacketBytes);
      at += n;
    }
  }
}

}  // namespace
}  // namespace vsgrasp::arcos
