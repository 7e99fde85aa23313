#include "common/can/slcan_stream.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/can/candump.h"

namespace vsgrasp {
namespace {

// Feeds `bytes` in chunks of `chunk` (reads that split the stream anywhere) and
// returns the events as short strings: "frame 0C2#0A3C", "ok", "z", "BEL", "bad".
std::vector<std::string> Feed(SlcanStreamParser* parser, const std::string& bytes,
                              size_t chunk = 1000) {
  std::vector<std::string> out;
  for (size_t at = 0; at < bytes.size(); at += chunk) {
    const std::string piece = bytes.substr(at, chunk);
    for (char c : piece) {
      SlcanEvent e;
      if (!parser->Push(static_cast<uint8_t>(c), &e)) continue;
      switch (e.kind) {
        case SlcanEventKind::kFrame:
          out.push_back("frame " + FormatCandumpFrame(e.frame));
          break;
        case SlcanEventKind::kOk:
          out.push_back("ok");
          break;
        case SlcanEventKind::kTransmitted:
          out.push_back("z");
          break;
        case SlcanEventKind::kError:
          out.push_back("BEL");
          break;
        case SlcanEventKind::kBadLine:
          out.push_back(std::string("bad ") + SlcanLineErrorName(e.line_error));
          break;
      }
    }
  }
  return out;
}

const std::string kStream = std::string("\r") + "z\r" + "Z\r" + "\x07" + "t0A380B0E000080BF1001\r" +
                            "T1ABCDEF01FF\r" + "r0C22\r";
const std::vector<std::string> kEvents = {
    "ok", "z", "z", "BEL", "frame 0A3#0B0E000080BF1001", "frame 1ABCDEF0#FF", "frame 0C2#R2"};

TEST(SlcanStreamTest, ParsesAnswersAndFrames) {
  SlcanStreamParser parser;
  EXPECT_EQ(Feed(&parser, kStream), kEvents);
  EXPECT_EQ(parser.stats().frames, 3u);
  EXPECT_EQ(parser.stats().oks, 1u);
  EXPECT_EQ(parser.stats().transmitted, 2u);
  EXPECT_EQ(parser.stats().errors, 1u);
  EXPECT_EQ(parser.stats().bad_lines, 0u);
}

TEST(SlcanStreamTest, GivesTheSameEventsWhateverTheReadsSplit) {
  for (size_t chunk = 1; chunk <= kStream.size(); ++chunk) {
    SlcanStreamParser parser;
    EXPECT_EQ(Feed(&parser, kStream, chunk), kEvents) << "chunk " << chunk;
  }
}

TEST(SlcanStreamTest, DropsGarbageAndResynchronisesAtTheNextCarriageReturn) {
  SlcanStreamParser parser;
  const std::string bytes = std::string("\xff\x00garbage", 9) + "\r" + "t0C220A3C\r" + "t0C2\r" +
                            "V1013\r" + "t0C220A3C\r\n";
  EXPECT_EQ(Feed(&parser, bytes),
            (std::vector<std::string>{"bad not a frame line (t, T, r, R)", "frame 0C2#0A3C",
                                      "bad line length does not match its dlc",
                                      "bad not a frame line (t, T, r, R)", "frame 0C2#0A3C"}));
  EXPECT_EQ(parser.stats().bad_lines, 3u);
  EXPECT_EQ(parser.stats().frames, 2u);
}

TEST(SlcanStreamTest, DropsAnOverlongLineWholeAndHoldsNoMoreThanOneLine) {
  SlcanStreamParser parser;
  const std::string noise(10000, 'A');  // no '\r' for 10000 bytes
  EXPECT_EQ(Feed(&parser, "t0C2" + noise + "\r" + "t0C220A3C\r"),
            (std::vector<std::string>{"bad line too long", "frame 0C2#0A3C"}));
  EXPECT_EQ(parser.stats().bad_lines, 1u);
  static_assert(sizeof(SlcanStreamParser) < 128, "the parser holds one line, no buffer");
}

TEST(SlcanStreamTest, ABelInsideALineEndsItAndIsReported) {
  SlcanStreamParser parser;
  EXPECT_EQ(Feed(&parser, "t0C2\x07t0C220A3C\r"),
            (std::vector<std::string>{"BEL", "frame 0C2#0A3C"}));
  EXPECT_EQ(parser.stats().bad_lines, 1u);
  EXPECT_EQ(parser.stats().errors, 1u);
}

}  // namespace
}  // namespace vsgrasp
