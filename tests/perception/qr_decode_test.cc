// QR grid decoding (perception/qr_decode.h): Reed-Solomon errors and erasures,
// and whole symbols made by an independent encoder (OpenCV's, through
// common/mark/mark.h's QrModules) at every level, version 1..6, damaged.

#include "perception/qr_decode.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "common/mark/mark.h"
#include "common/mark/payload.h"
#include "tests/perception/qr_codeword_map.h"

namespace vsgrasp {
namespace {

using qr_internal::DecodeReedSolomon;
using qr_internal::EncodeReedSolomon;
using test::CodewordMap21;

std::vector<unsigned char> RandomCodeword(std::mt19937& rng, int n, int ec) {
  std::vector<unsigned char> block(static_cast<size_t>(n));
  for (int i = 0; i < n - ec; ++i) block[i] = static_cast<unsigned char>(rng() & 0xFF);
  EncodeReedSolomon(block.data(), n, ec);
  return block;
}

// Distinct random positions, the first `f` of which are reported as erasures.
std::vector<int> RandomPositions(std::mt19937& rng, int n, int count) {
  std::vector<int> all(static_cast<size_t>(n));
  std::iota(all.begin(), all.end(), 0);
  std::shuffle(all.begin(), all.end(), rng);
  all.resize(size_t(count));
  return all;
}

TEST(ReedSolomon, EncodedBlocksHaveZeroSyndromes) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<unsigned char> block = RandomCodeword(rng, 26, 7);
    EXPECT_EQ(DecodeReedSolomon(block.data(), 26, 7, nullptr, 0, 0), 0);
  }
}

TEST(ReedSolomon, CorrectsErrorsAndErasuresWithinTheBound) {
  std::mt19937 rng(2);
  const int shapes[][2] = {{26, 7}, {44, 16}, {35, 22}, {50, 18}, {25, 16}};
  int checked = 0;
  for (const auto& shape : shapes) {
    const int n = shape[0], ec = shape[1];
    for (int spare = 0; spare <= 2; spare += 2)
      for (int f = 0; f <= ec - spare; ++f)
        for (int e = 0; 2 * e + f <= ec - spare; ++e) {
          const std::vector<unsigned char> clean = RandomCodeword(rng, n, ec);
          std::vector<unsigned char> got = clean;
          const std::vector<int> pos = RandomPositions(rng, n, e + f);
          // Erased symbols may hold anything (also their right value); errors differ.
          for (int k = 0; k < f; ++k) got[pos[k]] = static_cast<unsigned char>(rng() & 0xFF);
          for (int k = f; k < f + e; ++k)
            got[pos[k]] ^= static_cast<unsigned char>(1 + rng() % 255);
          const int errors = DecodeReedSolomon(got.data(), n, ec, pos.data(), f, spare);
          ASSERT_EQ(errors, e) << "n " << n << " ec " << ec << " f " << f << " e " << e;
          ASSERT_EQ(got, clean);
          ++checked;
        }
  }
  EXPECT_GT(checked, 300);
}

TEST(ReedSolomon, RefusesBeyondTheBoundAndNeverReturnsAWrongBlock) {
  std::mt19937 rng(3);
  int refused = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const int n = 44, ec = 16, spare = 2;
    const int f = int(rng() % 10);
    const int e = (ec - spare - f) / 2 + 1 + int(rng() % 3);  // one to three errors too many
    const std::vector<unsigned char> clean = RandomCodeword(rng, n, ec);
    std::vector<unsigned char> got = clean;
    const std::vector<int> pos = RandomPositions(rng, n, e + f);
    for (int k = 0; k < f; ++k) got[pos[k]] ^= static_cast<unsigned char>(1 + rng() % 255);
    for (int k = f; k < f + e; ++k) got[pos[k]] ^= static_cast<unsigned char>(1 + rng() % 255);
    const int errors = DecodeReedSolomon(got.data(), n, ec, pos.data(), f, spare);
    if (errors < 0) {
      ++refused;
    } else {
      ASSERT_NE(got, clean);  // it cannot have found the right one
      ADD_FAILURE() << "accepted a block outside the decoding bound (trial " << trial << ")";
    }
  }
  EXPECT_EQ(refused, 1000);
}

TEST(ReedSolomon, RejectsBadArguments) {
  std::vector<unsigned char> block(26, 0);
  const int bad[1] = {30};
  EXPECT_EQ(DecodeReedSolomon(block.data(), 26, 7, nullptr, 0, 8), -1);  // spare > ec
  block[3] = 1;
  EXPECT_EQ(DecodeReedSolomon(block.data(), 26, 7, bad, 1, 2), -1);  // erasure outside the block
}

const char* const kTexts[] = {
    "Cu108*08*12gMmf",          // canonical
    "Cu108*08*12gMmf;v1;D080",  // versioned
    "Zz999*99*99tTbr",
    "Ab1 01*01*01pHua with a longer tail to reach version 4 or more",
    "Ab1 01*01*01pHua;v2;a later extension",
    "Ab1 01*01*01pHua;v2;53 bytes, so version 5 at level Q",  // 5-Q: blocks of 33 and 34
};
// (Not a digits-only text: OpenCV 4.6's encoder writes those as broken byte-mode
// symbols that WeChatQRCode cannot read either.)

TEST(QrDecode, ReadsSymbolsOfAnIndependentEncoderAtEveryLevel) {
  int checked = 0, versions = 0;
  for (const char* text : kTexts)
    for (int l = 0; l < 4; ++l) {
      const QrEcLevel level = QrEcLevel(l);
      cv::Mat modules;
      try {
        modules = QrModules(text, level);
      } catch (const std::invalid_argument&) {
        continue;  // too long for version 40? not for these texts
      }
      if ((modules.rows - 17) / 4 > 6) continue;
      const QrDecodeResult r = DecodeQrModules(modules);
      ASSERT_TRUE(r.ok) << text << " level " << QrEcLevelName(level) << ": " << r.error;
      EXPECT_EQ(r.text, text);
      EXPECT_EQ(r.level, level);
      EXPECT_EQ(r.version, (modules.rows - 17) / 4);
      EXPECT_EQ(r.corrected_errors, 0);
      ++checked;
      versions |= 1 << r.version;
    }
  EXPECT_GE(checked, 20);
  EXPECT_EQ(versions, 0b1111110) << "versions 1..6 all exercised";
}

TEST(QrDecode, FormatInformationSurvivesBitErrors) {
  cv::Mat modules = QrModules(kTexts[0], QrEcLevel::kM);
  // Three wrong bits in the first copy, the second copy wiped: still read.
  modules.at<uchar>(8, 0) ^= 1;
  modules.at<uchar>(8, 2) ^= 1;
  modules.at<uchar>(2, 8) ^= 1;
  for (int r = modules.rows - 7; r < modules.rows; ++r) modules.at<uchar>(r, 8) = 1;
  for (int c = modules.cols - 8; c < modules.cols; ++c) modules.at<uchar>(8, c) = 1;
  const QrDecodeResult r = DecodeQrModules(modules);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.text, kTexts[0]);
}

// A bar over the lower right of the symbol (as a finger over the code), every
// covered module read wrong: with those modules marked unreliable it decodes by
// erasures; without, the errors are too many for levels L and M.
TEST(QrDecode, CoveredModulesDecodeAsErasures) {
  for (int l = 0; l < 4; ++l) {
    const QrEcLevel level = QrEcLevel(l);
    const cv::Mat clean = QrModules(kTexts[0], level);
    const int N = clean.rows;
    cv::Mat covered = clean.clone();
    cv::Mat reliability(N, N, CV_32F, cv::Scalar(1.0f));
    // Columns N-5.. N-1, rows 9..N-1: the first data codewords' area.
    int hidden = 0;
    const int width = level == QrEcLevel::kL ? 2 : 4;
    for (int r = 9; r < N; ++r)
      for (int c = N - width; c < N; ++c) {
        covered.at<uchar>(r, c) ^= 1;
        reliability.at<float>(r, c) = 0.0f;
        ++hidden;
      }
    const QrDecodeResult without = DecodeQrModules(covered);
    const QrDecodeResult with = DecodeQrModules(covered, reliability);
    ASSERT_TRUE(with.ok) << QrEcLevelName(level) << ": " << with.error;
    EXPECT_EQ(with.text, kTexts[0]);
    EXPECT_GT(hidden, 20);
    if (without.ok) {
      EXPECT_EQ(without.text, kTexts[0]);  // never a wrong text
    } else {
      EXPECT_GT(with.erasures, 0);
    }
    if (level == QrEcLevel::kL || level == QrEcLevel::kM) {
      EXPECT_FALSE(without.ok) << "the bar was meant to beat errors-only decoding";
    }
  }
}

// The canonical payload's 1-L symbol with the given codewords wrong (every
// module of theirs flipped) and reported unreliable.
void Damage(const cv::Mat& clean, const std::vector<int>& codewords, cv::Mat* modules,
            cv::Mat* reliability) {
  const cv::Mat map = CodewordMap21();
  *modules = clean.clone();
  *reliability = cv::Mat(21, 21, CV_32F, cv::Scalar(1.0f));
  for (int r = 0; r < 21; ++r)
    for (int c = 0; c < 21; ++c)
      if (std::find(codewords.begin(), codewords.end(), map.at<int>(r, c)) != codewords.end()) {
        modules->at<uchar>(r, c) ^= 1;
        reliability->at<float>(r, c) = 0.0f;
      }
}

QrDecodeOptions PayloadAware() {
  QrDecodeOptions o;
  o.assumed_byte_counts = {kCanonicalPayloadBytes, kCanonicalPayloadBytes + 8};
  const auto bits = CanonicalPayloadKnownBits();
  o.known_byte_bits.assign(bits.begin(), bits.end());
  o.accept_text = [](const std::string& t) { return DecodePayload(t).ok; };
  return o;
}

TEST(QrDecode, ErasuresGoToTheCodewordsWithTheMostUnsureModules) {
  // Four codewords wholly wrong and unsure (under an occluder), and two right
  // ones earlier in the stream with a single unsure module each (its edge):
  // every candidate's least reliability is 0, so ranking by it alone erases
  // the two right ones first and leaves two errors (4 + 2 * 2 > 7 - 3). Ranked
  // by the summed doubt, the four wrong ones are erased and it decodes.
  const std::string text = "Cu108*08*12gMmf";
  const cv::Mat clean = QrModules(text, QrEcLevel::kL);
  ASSERT_EQ(clean.rows, 21);
  cv::Mat modules, reliability;
  Damage(clean, {11, 12, 13, 14}, &modules, &reliability);
  const cv::Mat map = CodewordMap21();
  for (int decoy : {2, 3}) {
    bool done = false;
    for (int r = 0; r < 21 && !done; ++r)
      for (int c = 0; c < 21 && !done; ++c)
        if (map.at<int>(r, c) == decoy) {
          reliability.at<float>(r, c) = 0.0f;
          done = true;
        }
    ASSERT_TRUE(done);
  }
  const QrDecodeResult r = DecodeQrModules(modules, reliability);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.text, text);
  EXPECT_EQ(r.erasures, 4);
  EXPECT_EQ(r.corrected_errors, 0);
  // One wrong codeword more than the check symbols allow still fails.
  Damage(clean, {11, 12, 13, 14, 15}, &modules, &reliability);
  EXPECT_FALSE(DecodeQrModules(modules, reliability).ok);
}

TEST(QrDecode, ByteModeHypothesisFixesTheHeaderAndPadCodewords) {
  const std::string text = "Cu108*08*12gMmf";
  const cv::Mat clean = QrModules(text, QrEcLevel::kL);
  ASSERT_EQ(clean.rows, 21);
  // The header (codeword 0), both pads (17, 18) and two data codewords erased:
  // 5 erasures, one more than version 1-L allows (7 check symbols, 3 reserved).
  cv::Mat modules, reliability;
  Damage(clean, {0, 4, 9, 17, 18}, &modules, &reliability);
  EXPECT_FALSE(DecodeQrModules(modules, reliability).ok);
  QrDecodeOptions hypothesis;
  hypothesis.assumed_byte_counts = {23, kCanonicalPayloadBytes};  // the wrong length first
  const QrDecodeResult r = DecodeQrModules(modules, reliability, hypothesis);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.text, text);
  // Only the two unfixed codewords needed correcting (fixed ones are neither
  // erased nor errors).
  EXPECT_EQ(r.erasures + r.corrected_errors, 2);
  // A length that does not fit the symbol, or no length: no decode, as without
  // a hypothesis.
  hypothesis.assumed_byte_counts = {18};
  EXPECT_FALSE(DecodeQrModules(modules, reliability, hypothesis).ok);
}

TEST(QrDecode, KnownPayloadBitsFixTheSeparatorCodewords) {
  // In a 1-L symbol the canonical payload's byte i spans the low nibble of
  // codeword 1 + i and the high nibble of 2 + i: codewords 7 and 10 are the
  // '*' separators' low nibbles and the next digits' high nibbles, 0xA3.
  const std::string text = "Cu108*08*12gMmf";
  const cv::Mat clean = QrModules(text, QrEcLevel::kL);
  cv::Mat modules, reliability;
  Damage(clean, {3, 7, 10, 12, 14}, &modules, &reliability);  // 5 erasures
  QrDecodeOptions lengths_only;
  lengths_only.assumed_byte_counts = {kCanonicalPayloadBytes};
  EXPECT_FALSE(DecodeQrModules(modules, reliability, lengths_only).ok);
  QrDecodeOptions with_bits = lengths_only;
  const auto bits = CanonicalPayloadKnownBits();
  with_bits.known_byte_bits.assign(bits.begin(), bits.end());
  const QrDecodeResult r = DecodeQrModules(modules, reliability, with_bits);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.text, text);
  EXPECT_EQ(r.erasures + r.corrected_errors, 3);
  // A payload whose separators are elsewhere would contradict the fixed
  // values; it must then fail, not decode to something else.
  const std::string other = "Cu1080808*12gMm";  // 15 bytes, no '*' at byte 5
  Damage(QrModules(other, QrEcLevel::kL), {3, 12, 14}, &modules, &reliability);
  const QrDecodeResult o = DecodeQrModules(modules, reliability, with_bits);
  EXPECT_TRUE(!o.ok || o.text == other) << o.text;
}

TEST(QrDecode, ATextCheckStandsInForOneCheckSymbol) {
  const std::string text = "Cu108*08*12gMmf";
  const cv::Mat clean = QrModules(text, QrEcLevel::kL);
  // Six data codewords erased, none of them fixed by the byte-mode hypothesis.
  cv::Mat modules, reliability;
  Damage(clean, {2, 5, 8, 11, 13, 15}, &modules, &reliability);
  EXPECT_FALSE(DecodeQrModules(modules, reliability).ok);
  QrDecodeOptions options = PayloadAware();
  options.accept_text = nullptr;
  EXPECT_FALSE(DecodeQrModules(modules, reliability, options).ok)
      << "the hypothesis alone fixes none of them";
  options = PayloadAware();
  const QrDecodeResult r = DecodeQrModules(modules, reliability, options);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.text, text);
  EXPECT_EQ(r.erasures, 6);
  // The check is enforced: a text it refuses is not returned.
  options.accept_text = [](const std::string&) { return false; };
  EXPECT_FALSE(DecodeQrModules(modules, reliability, options).ok);
  // Seven erasures stay beyond it (one check symbol is always kept).
  Damage(clean, {2, 5, 8, 11, 13, 15, 16}, &modules, &reliability);
  EXPECT_FALSE(DecodeQrModules(modules, reliability, PayloadAware()).ok);
}

TEST(QrDecode, PayloadAwareDecodingNeverReturnsAWrongPayload) {
  // Symbols damaged at or beyond what can be repaired (7 to 10 codewords
  // randomized, two of them silently, the rest reported unreliable; some are
  // still read when the damage falls on fixed codewords), and garbage grids:
  // the relaxed guard must never produce a valid payload that is not the
  // printed one.
  std::mt19937 rng(5);
  const std::string text = "Cu108*08*12gMmf";
  const cv::Mat clean = QrModules(text, QrEcLevel::kL);
  const cv::Mat map = CodewordMap21();
  int wrong = 0, right = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    const int damaged = 7 + int(rng() % 4);
    const std::vector<int> cws = RandomPositions(rng, 26, damaged);
    cv::Mat modules = clean.clone();
    cv::Mat reliability(21, 21, CV_32F, cv::Scalar(1.0f));
    for (int r = 0; r < 21; ++r)
      for (int c = 0; c < 21; ++c) {
        const int k = map.at<int>(r, c);
        const auto it = std::find(cws.begin(), cws.end(), k);
        if (it == cws.end()) continue;
        modules.at<uchar>(r, c) = uchar(rng() & 1);
        // The first two are silent errors, the rest erasure candidates.
        if (it - cws.begin() >= 2) reliability.at<float>(r, c) = float(rng() % 30) / 100.0f;
      }
    const QrDecodeResult r = DecodeQrModules(modules, reliability, PayloadAware());
    if (r.ok) (r.text == text ? right : wrong)++;
  }
  for (int trial = 0; trial < 1500; ++trial) {
    cv::Mat modules = clean.clone(), reliability(21, 21, CV_32F);
    for (int r = 0; r < 21; ++r)
      for (int c = 0; c < 21; ++c) {
        if (map.at<int>(r, c) >= 0) modules.at<uchar>(r, c) = uchar(rng() & 1);
        reliability.at<float>(r, c) = float(rng() % 100) / 100.0f;
      }
    const QrDecodeResult r = DecodeQrModules(modules, reliability, PayloadAware());
    if (r.ok) (r.text == text ? right : wrong)++;
  }
  EXPECT_EQ(wrong, 0) << right << " decoded right";
}

TEST(QrDecode, GarbageAndBadGridsFailCleanly) {
  std::mt19937 rng(4);
  int accepted = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int N = 21 + 4 * int(rng() % 3);
    cv::Mat modules(N, N, CV_8U);
    for (int r = 0; r < N; ++r)
      for (int c = 0; c < N; ++c) modules.at<uchar>(r, c) = uchar(rng() & 1);
    accepted += DecodeQrModules(modules).ok;
  }
  EXPECT_EQ(accepted, 0);
  EXPECT_FALSE(DecodeQrModules(cv::Mat()).ok);
  EXPECT_FALSE(DecodeQrModules(cv::Mat(22, 22, CV_8U, cv::Scalar(0))).ok);
  EXPECT_FALSE(DecodeQrModules(cv::Mat(21, 21, CV_32F, cv::Scalar(0))).ok);
  EXPECT_FALSE(DecodeQrModules(cv::Mat(45, 45, CV_8U, cv::Scalar(0))).ok);  // version 7
  const cv::Mat m = QrModules(kTexts[0]);
  EXPECT_FALSE(DecodeQrModules(m, cv::Mat(5, 5, CV_32F, cv::Scalar(1))).ok);
  // Rotated a quarter turn: the format information no longer reads as one.
  cv::Mat turned;
  cv::rotate(m, turned, cv::ROTATE_90_CLOCKWISE);
  const QrDecodeResult r = DecodeQrModules(turned);
  EXPECT_FALSE(r.ok && r.text == kTexts[0]);
}

}  // namespace
}  // namespace vsgrasp
