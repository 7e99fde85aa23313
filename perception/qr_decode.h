#pragma once

// QR symbol decoding from a sampled module grid (ISO/IEC 18004:2015), written
// for the code reader (perception/code_reader.h): the reader has already found,
// rectified and sampled the symbol with the ring's geometry, so what is left is
// the bit-level part: format information (BCH), unmasking, codeword placement,
// Reed-Solomon decoding over GF(256) with errors AND erasures, and the segment
// parser (numeric, alphanumeric, byte).
//
// Why our own rather than zbar's: zbar corrects errors only. A module
// grid sampled from an image knows which modules it is unsure of (a sample
// between the dark and light levels, or a colour that is neither ink nor paper,
// as where a finger covers the code); declaring those codewords erased doubles
// what Reed-Solomon can repair (2 e + f <= ec codewords, e errors, f erasures),
// which is what lets a partly covered code decode. It also costs microseconds
// where zbar's scan of a redrawn symbol takes ~0.2 ms.
//
// Scope: versions 1 to 6 (21 to 41 modules; no version-information blocks),
// all four error-correction levels, modes numeric, alphanumeric and byte
// (ECI, Kanji and structured append are reported as unsupported). Mirrored
// symbols are not tried (a mark is seen from its printed side).
//
// Misdecoding guard: a decode is accepted only with at least
// `min_spare_check_symbols` check symbols (per block) left unused by the
// correction (2 e + f <= ec - spare, and never fewer than the standard's
// misdecode-protection symbols p for the small versions), and, when anything
// was corrected, only if the bit stream ends as the standard requires
// (terminator, then 0xEC 0x11 pad codewords).

#include <array>
#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/mark/mark.h"  // QrEcLevel

namespace vsgrasp {

struct QrDecodeOptions {
  /// Check symbols per block left unused by the correction (see the file
  /// comment). 2 keeps a wrong acceptance of a badly damaged block near
  /// 256^-2 per attempt before the stream checks.
  int min_spare_check_symbols = 2;
  /// Codewords whose least reliable module is below this are erasure
  /// candidates (reliability in the units the caller gives, 0 = no idea).
  float erasure_reliability = 0.35f;
  /// Stream hypotheses, tried only when the symbol does not decode as read:
  /// for each byte count, "the data is one byte-mode segment of that many
  /// bytes" fixes the codewords holding the mode and count indicator and the
  /// pad codewords after the terminator, which are then set instead of read
  /// (neither errors nor erasures: a covered pad costs nothing). The distance of
  /// the code on the other codewords is unchanged, so the misdecoding guard is
  /// too. The mark's canonical payload (15 bytes, common/mark/payload.h) in a
  /// version 1-L symbol fixes 3 of its 19 data codewords.
  std::vector<int> assumed_byte_counts;
  /// Bits of the segment's bytes the hypothesis also knows, per byte index
  /// {mask, value} (e.g. a fixed separator character, or the high nibble of a
  /// digit); a codeword all of whose bits are then known is fixed too.
  std::vector<std::array<std::uint8_t, 2>> known_byte_bits;
  /// A caller's check of the decoded text (e.g. the payload grammar). When set,
  /// a symbol that decodes neither as read nor under a stream hypothesis within
  /// the standard guard is retried with only `min_spare_with_accepted_text`
  /// check symbols per block left unused (2 e + f <= ec - spare), and such a
  /// decode is kept only if its text passes: the text check then stands in for
  /// the check symbols given up (a misdecode yields bytes that are close to
  /// random where it corrected, which a strict grammar rejects).
  std::function<bool(const std::string&)> accept_text;
  int min_spare_with_accepted_text = 1;
};

struct QrDecodeResult {
  bool ok = false;
  std::string text;
  int version = 0;
  QrEcLevel level = QrEcLevel::kL;
  int mask = -1;
  int corrected_errors = 0;  // codewords, all blocks
  int erasures = 0;          // codewords declared erased in the accepted decode
  std::string error;         // when !ok: why (for tests and logs)
};

/// Decodes the grid `modules` (N x N CV_8U, non-zero = dark, printed
/// orientation, no quiet zone). `reliability` (optional, N x N CV_32F, >= 0)
/// ranks how sure each module is; without it only errors are corrected. Never
/// throws.
QrDecodeResult DecodeQrModules(const cv::Mat& modules, const cv::Mat& reliability = cv::Mat(),
                               const QrDecodeOptions& options = QrDecodeOptions());

namespace qr_internal {
/// Reed-Solomon decoding of one block in place (QR's code: GF(256) with
/// x^8 + x^4 + x^3 + x^2 + 1, generator roots alpha^0 .. alpha^(ec-1), the first
/// codeword the highest-degree coefficient). `erasures`: indices into the
/// block. Returns the number of errors corrected besides the erasures, or -1 if
/// the block cannot be decoded within 2 e + f <= ec - spare. Exposed for tests.
int DecodeReedSolomon(unsigned char* block, int n, int ec, const int* erasures, int n_erasures,
                      int spare);
/// The ec check symbols of data (n - ec bytes) appended: the encoder, for tests.
void EncodeReedSolomon(unsigned char* block, int n, int ec);
}  // namespace qr_internal

}  // namespace vsgrasp
