#include "perception/qr_decode.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace vsgrasp {

namespace {

// GF(256) with the QR field polynomial x^8 + x^4 + x^3 + x^2 + 1 (0x11D),
// generator alpha = 2. exp is doubled so products need no modulo.
struct Gf {
  std::array<std::uint8_t, 512> exp{};
  std::array<int, 256> log{};
  Gf() {
    int x = 1;
    for (int i = 0; i < 255; ++i) {
      exp[i] = std::uint8_t(x);
      log[x] = i;
      x <<= 1;
      if (x & 0x100) x ^= 0x11D;
    }
    for (int i = 255; i < 512; ++i) exp[i] = exp[i - 255];
    log[0] = -1;
  }
  std::uint8_t Mul(std::uint8_t a, std::uint8_t b) const {
    return (a && b) ? exp[log[a] + log[b]] : 0;
  }
  std::uint8_t Div(std::uint8_t a, std::uint8_t b) const {  // b != 0
    return a ? exp[log[a] + 255 - log[b]] : 0;
  }
  std::uint8_t Pow(int e) const { return exp[((e % 255) + 255) % 255]; }  // alpha^e
};
const Gf& Field() {
  static const Gf gf;
  return gf;
}

// Polynomials as coefficient vectors, lowest degree first.
using Poly = std::vector<std::uint8_t>;
std::uint8_t Eval(const Gf& gf, const Poly& p, std::uint8_t x) {
  std::uint8_t y = 0;
  for (size_t i = p.size(); i-- > 0;) y = std::uint8_t(gf.Mul(y, x) ^ p[i]);
  return y;
}

// ISO/IEC 18004 Table 9, versions 1..6: per EC level (L, M, Q, H) the blocks
// as (count, total codewords, data codewords) for up to two block sizes.
struct BlockSpec {
  int count1, total1, data1, count2, total2, data2;
};
constexpr BlockSpec kBlocks[6][4] = {
    {{1, 26, 19, 0, 0, 0}, {1, 26, 16, 0, 0, 0}, {1, 26, 13, 0, 0, 0}, {1, 26, 9, 0, 0, 0}},
    {{1, 44, 34, 0, 0, 0}, {1, 44, 28, 0, 0, 0}, {1, 44, 22, 0, 0, 0}, {1, 44, 16, 0, 0, 0}},
    {{1, 70, 55, 0, 0, 0}, {1, 70, 44, 0, 0, 0}, {2, 35, 17, 0, 0, 0}, {2, 35, 13, 0, 0, 0}},
    {{1, 100, 80, 0, 0, 0}, {2, 50, 32, 0, 0, 0}, {2, 50, 24, 0, 0, 0}, {4, 25, 9, 0, 0, 0}},
    {{1, 134, 108, 0, 0, 0}, {2, 67, 43, 0, 0, 0}, {2, 33, 15, 2, 34, 16}, {2, 33, 11, 2, 34, 12}},
    {{2, 86, 68, 0, 0, 0}, {4, 43, 27, 0, 0, 0}, {4, 43, 19, 0, 0, 0}, {4, 43, 15, 0, 0, 0}},
};
// Misdecode-protection symbols p (Table 9 note): codewords that must not be
// used for correction.
int ProtectionSymbols(int version, QrEcLevel level) {
  if (version == 1) return level == QrEcLevel::kL ? 3 : (level == QrEcLevel::kM ? 2 : 1);
  if (version == 2 && level == QrEcLevel::kL) return 2;
  if (version == 3 && level == QrEcLevel::kL) return 1;
  return 0;
}

// Format information: 5 data bits (EC level indicator, mask) in a BCH(15, 5)
// code, XORed with 0x5412. The indicator bits are L 01, M 00, Q 11, H 10.
int FormatCode(QrEcLevel level, int mask) {
  static constexpr int kIndicator[4] = {1, 0, 3, 2};
  const int data = (kIndicator[int(level)] << 3) | mask;
  int rem = data << 10;
  for (int bit = 14; bit >= 10; --bit)
    if (rem & (1 << bit)) rem ^= 0x537 << (bit - 10);
  return ((data << 10) | rem) ^ 0x5412;
}

bool Masked(int mask, int i, int j) {  // i row, j column
  switch (mask) {
    case 0:
      return (i + j) % 2 == 0;
    case 1:
      return i % 2 == 0;
    case 2:
      return j % 3 == 0;
    case 3:
      return (i + j) % 3 == 0;
    case 4:
      return (i / 2 + j / 3) % 2 == 0;
    case 5:
      return (i * j) % 2 + (i * j) % 3 == 0;
    case 6:
      return ((i * j) % 2 + (i * j) % 3) % 2 == 0;
    default:
      return ((i + j) % 2 + (i * j) % 3) % 2 == 0;
  }
}

// Function modules of a version 1..6 symbol (finders with separators and
// format areas, timing, the one alignment pattern, the dark module).
bool IsFunction(int N, int version, int r, int c) {
  if (r < 9 && c < 9) return true;
  if (r < 9 && c >= N - 8) return true;
  if (r >= N - 8 && c < 9) return true;
  if (r == 6 || c == 6) return true;
  if (version >= 2 && std::abs(r - (N - 7)) <= 2 && std::abs(c - (N - 7)) <= 2) return true;
  return false;
}

class BitReader {
 public:
  explicit BitReader(const std::vector<std::uint8_t>& bytes) : bytes_(bytes) {}
  int Available() const { return int(bytes_.size()) * 8 - pos_; }
  int Read(int n) {  // n <= Available()
    int v = 0;
    for (int k = 0; k < n; ++k, ++pos_)
      v = (v << 1) | ((bytes_[pos_ >> 3] >> (7 - (pos_ & 7))) & 1);
    return v;
  }
  int pos() const { return pos_; }

 private:
  const std::vector<std::uint8_t>& bytes_;
  int pos_ = 0;
};

// The data bit stream into text. Returns false (with a reason) on anything
// malformed; `strict_end` also requires the standard's terminator and padding.
bool ParseSegments(const std::vector<std::uint8_t>& data, bool strict_end, std::string* text,
                   std::string* error) {
  static const char kAlnum[] = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ $%*+-./:";
  BitReader in(data);
  text->clear();
  bool terminated = false;
  while (in.Available() >= 4) {
    const int mode = in.Read(4);
    if (mode == 0) {
      terminated = true;
      break;
    }
    if (mode == 1) {  // numeric
      if (in.Available() < 10) return *error = "truncated numeric count", false;
      int count = in.Read(10);
      while (count >= 3) {
        if (in.Available() < 10) return *error = "truncated numeric data", false;
        const int v = in.Read(10);
        if (v > 999) return *error = "bad numeric triple", false;
        text->push_back(char('0' + v / 100));
        text->push_back(char('0' + v / 10 % 10));
        text->push_back(char('0' + v % 10));
        count -= 3;
      }
      if (count > 0) {
        const int bits = count == 2 ? 7 : 4;
        if (in.Available() < bits) return *error = "truncated numeric data", false;
        const int v = in.Read(bits);
        if (v >= (count == 2 ? 100 : 10)) return *error = "bad numeric digits", false;
        if (count == 2) text->push_back(char('0' + v / 10));
        text->push_back(char('0' + v % 10));
      }
    } else if (mode == 2) {  // alphanumeric
      if (in.Available() < 9) return *error = "truncated alphanumeric count", false;
      int count = in.Read(9);
      while (count >= 2) {
        if (in.Available() < 11) return *error = "truncated alphanumeric data", false;
        const int v = in.Read(11);
        if (v >= 45 * 45) return *error = "bad alphanumeric pair", false;
        text->push_back(kAlnum[v / 45]);
        text->push_back(kAlnum[v % 45]);
        count -= 2;
      }
      if (count == 1) {
        if (in.Available() < 6) return *error = "truncated alphanumeric data", false;
        const int v = in.Read(6);
        if (v >= 45) return *error = "bad alphanumeric character", false;
        text->push_back(kAlnum[v]);
      }
    } else if (mode == 4) {  // byte
      if (in.Available() < 8) return *error = "truncated byte count", false;
      const int count = in.Read(8);
      if (in.Available() < 8 * count) return *error = "truncated byte data", false;
      for (int k = 0; k < count; ++k) text->push_back(char(in.Read(8)));
    } else {
      return *error = "unsupported mode " + std::to_string(mode), false;
    }
  }
  if (text->empty()) return *error = "no data", false;
  if (strict_end) {
    // Up to 4 terminator bits (fewer when the symbol is full), zeros to the
    // byte boundary, then 0xEC 0x11 alternately.
    if (!terminated && in.Available() > 0) {
      if (in.Read(in.Available()) != 0) return *error = "bad terminator", false;
    }
    const int to_byte = (8 - in.pos() % 8) % 8;
    if (to_byte > in.Available() || (to_byte > 0 && in.Read(to_byte) != 0))
      return *error = "bad terminator", false;
    for (int k = 0; in.Available() >= 8; ++k) {
      if (in.Read(8) != (k % 2 == 0 ? 0xEC : 0x11)) return *error = "bad padding", false;
    }
  }
  return true;
}

}  // namespace

// The data codewords fixed by the hypothesis "the stream is one byte-mode
// segment of `count` bytes" (versions 1..9: 8-bit count): mode 0100 and the
// count in the first 12 bits, the bits of the segment's bytes the caller knows
// (`byte_bits`: per byte {mask, value}), the 4-bit terminator, zero bits to the
// byte boundary, then 0xEC 0x11 pad codewords. Only whole codewords whose every
// bit is fixed are returned (value, or -1) in `known`, indexed like the data
// stream. False if the segment does not fit `data_total` codewords.
bool KnownByteModeCodewords(int version, int data_total, int count,
                            const std::vector<std::array<std::uint8_t, 2>>& byte_bits,
                            std::vector<int>* known) {
  if (version < 1 || version > 9 || count < 1 || count > 255) return false;
  const int bits = 4 + 8 + 8 * count;
  if (bits > 8 * data_total) return false;
  std::vector<int> bit(size_t(8 * data_total), -1);  // -1 unknown, else 0/1
  auto put = [&](int at, int value, int n_bits, int mask) {
    for (int k = 0; k < n_bits; ++k)
      if ((mask >> (n_bits - 1 - k)) & 1) bit[size_t(at + k)] = (value >> (n_bits - 1 - k)) & 1;
  };
  put(0, 0x4, 4, 0xF);
  put(4, count, 8, 0xFF);
  for (int i = 0; i < count && i < int(byte_bits.size()); ++i)
    put(12 + 8 * i, byte_bits[i][1], 8, byte_bits[i][0]);
  const int terminator_end = std::min(8 * data_total, bits + 4);
  for (int b = bits; b < terminator_end; ++b) bit[size_t(b)] = 0;
  const int first_pad = (terminator_end + 7) / 8;
  for (int b = terminator_end; b < 8 * first_pad; ++b) bit[size_t(b)] = 0;
  for (int k = first_pad, j = 0; k < data_total; ++k, ++j)
    put(8 * k, (j % 2 == 0) ? 0xEC : 0x11, 8, 0xFF);
  known->assign(size_t(data_total), -1);
  for (int k = 0; k < data_total; ++k) {
    int v = 0;
    bool all = true;
    for (int b = 0; b < 8 && all; ++b) {
      all = bit[size_t(8 * k + b)] >= 0;
      v = (v << 1) | std::max(0, bit[size_t(8 * k + b)]);
    }
    if (all) (*known)[size_t(k)] = v;
  }
  return true;
}

namespace qr_internal {

void EncodeReedSolomon(unsigned char* block, int n, int ec) {
  const Gf& gf = Field();
  // g(x) = prod (x - alpha^i), i < ec; highest degree first here.
  std::vector<std::uint8_t> g(1, 1);
  for (int i = 0; i < ec; ++i) {
    std::vector<std::uint8_t> next(g.size() + 1, 0);
    for (size_t k = 0; k < g.size(); ++k) {
      next[k] ^= g[k];
      next[k + 1] ^= gf.Mul(g[k], gf.Pow(i));
    }
    g.swap(next);
  }
  std::vector<std::uint8_t> rem(ec, 0);
  for (int i = 0; i < n - ec; ++i) {
    const std::uint8_t factor = block[i] ^ rem[0];
    std::rotate(rem.begin(), rem.begin() + 1, rem.end());
    rem[ec - 1] = 0;
    for (int k = 0; k < ec; ++k) rem[k] ^= gf.Mul(g[k + 1], factor);
  }
  for (int k = 0; k < ec; ++k) block[n - ec + k] = rem[k];
}

// Errors-and-erasures decoding: Berlekamp-Massey started from the erasure
// locator (Blahut, "Algebraic Codes for Data Transmission", 2003, §7.5), Chien
// search for the roots, Forney's formula for the values. Codeword index i is
// the coefficient of x^(n-1-i), so its locator is X = alpha^(n-1-i).
int DecodeReedSolomon(unsigned char* r, int n, int ec, const int* erasures, int f, int spare) {
  const Gf& gf = Field();
  if (n <= ec || ec <= 0 || f < 0 || f > ec - spare) return -1;
  Poly S(ec, 0);
  bool clean = true;
  for (int j = 0; j < ec; ++j) {
    const std::uint8_t x = gf.Pow(j);
    std::uint8_t s = 0;
    for (int i = 0; i < n; ++i) s = std::uint8_t(gf.Mul(s, x) ^ r[i]);
    S[j] = s;
    clean &= s == 0;
  }
  if (clean) return 0;
  Poly lambda(1, 1);
  for (int k = 0; k < f; ++k) {
    if (erasures[k] < 0 || erasures[k] >= n) return -1;
    const std::uint8_t X = gf.Pow(n - 1 - erasures[k]);
    lambda.push_back(0);
    for (size_t i = lambda.size() - 1; i > 0; --i)
      lambda[i] ^= gf.Mul(lambda[i - 1], X);  // *= (1 + X x)
  }
  Poly B = lambda;
  int L = f;
  for (int step = f; step < ec; ++step) {
    std::uint8_t delta = 0;
    for (int i = 0; i <= L && i < int(lambda.size()); ++i) delta ^= gf.Mul(lambda[i], S[step - i]);
    B.insert(B.begin(), 0);  // B *= x
    if (delta == 0) continue;
    Poly T = lambda;
    if (T.size() < B.size()) T.resize(B.size(), 0);
    for (size_t i = 0; i < B.size(); ++i) T[i] ^= gf.Mul(delta, B[i]);
    if (2 * L <= step + f) {
      B = lambda;
      const std::uint8_t inv = gf.Div(1, delta);
      for (std::uint8_t& b : B) b = gf.Mul(b, inv);
      L = step + 1 + f - L;
    }
    lambda.swap(T);
  }
  while (lambda.size() > 1 && lambda.back() == 0) lambda.pop_back();
  const int degree = int(lambda.size()) - 1;
  const int errors = L - f;
  if (degree != L || errors < 0 || 2 * errors + f > ec - spare) return -1;
  // Chien search over the n positions of this (shortened) code.
  std::vector<int> where;
  for (int i = 0; i < n; ++i) {
    const std::uint8_t X_inv = gf.Pow(-(n - 1 - i));
    if (Eval(gf, lambda, X_inv) == 0) where.push_back(i);
  }
  if (int(where.size()) != degree) return -1;
  // Omega = S Lambda mod x^ec; Forney with first root alpha^0: e = X Omega(X^-1) / Lambda'(X^-1).
  Poly omega(ec, 0);
  for (int i = 0; i < ec; ++i)
    for (int k = 0; k <= i && k < int(lambda.size()); ++k) omega[i] ^= gf.Mul(S[i - k], lambda[k]);
  Poly dlambda(std::max<size_t>(1, lambda.size() - 1), 0);
  for (size_t i = 1; i < lambda.size(); i += 2) dlambda[i - 1] = lambda[i];
  for (int i : where) {
    const std::uint8_t X = gf.Pow(n - 1 - i), X_inv = gf.Pow(-(n - 1 - i));
    const std::uint8_t den = Eval(gf, dlambda, X_inv);
    if (den == 0) return -1;
    r[i] ^= gf.Mul(X, gf.Div(Eval(gf, omega, X_inv), den));
  }
  for (int j = 0; j < ec; ++j) {
    const std::uint8_t x = gf.Pow(j);
    std::uint8_t s = 0;
    for (int i = 0; i < n; ++i) s = std::uint8_t(gf.Mul(s, x) ^ r[i]);
    if (s != 0) return -1;
  }
  return errors;
}

}  // namespace qr_internal

QrDecodeResult DecodeQrModules(const cv::Mat& modules, const cv::Mat& reliability,
                               const QrDecodeOptions& options) {
  QrDecodeResult out;
  const int N = modules.rows;
  if (modules.type() != CV_8UC1 || modules.cols != N || N < 21 || (N - 17) % 4 != 0) {
    out.error = "not a QR module grid";
    return out;
  }
  const int version = (N - 17) / 4;
  if (version > 6) {
    out.error = "version " + std::to_string(version) + " not supported (1..6)";
    return out;
  }
  const bool have_rel = !reliability.empty();
  if (have_rel && (reliability.type() != CV_32FC1 || reliability.size() != modules.size())) {
    out.error = "reliability grid does not match the modules";
    return out;
  }
  auto dark = [&](int r, int c) { return modules.at<std::uint8_t>(r, c) != 0 ? 1 : 0; };

  // Format information, both copies (ISO/IEC 18004 §7.9), most significant bit first.
  int f1 = 0, f2 = 0;
  {
    const int rc1[15][2] = {{8, 0}, {8, 1}, {8, 2}, {8, 3}, {8, 4}, {8, 5}, {8, 7}, {8, 8},
                            {7, 8}, {5, 8}, {4, 8}, {3, 8}, {2, 8}, {1, 8}, {0, 8}};
    for (const auto& p : rc1) f1 = (f1 << 1) | dark(p[0], p[1]);
    for (int r = N - 1; r >= N - 7; --r) f2 = (f2 << 1) | dark(r, 8);
    for (int c = N - 8; c < N; ++c) f2 = (f2 << 1) | dark(8, c);
  }
  int best_distance = 99;
  for (int l = 0; l < 4; ++l)
    for (int m = 0; m < 8; ++m) {
      const int code = FormatCode(QrEcLevel(l), m);
      const int d = std::min(__builtin_popcount(code ^ f1), __builtin_popcount(code ^ f2));
      if (d < best_distance) {
        best_distance = d;
        out.level = QrEcLevel(l);
        out.mask = m;
      }
    }
  if (best_distance > 3) {  // the BCH code corrects 3 bit errors
    out.error = "unreadable format information";
    out.mask = -1;
    return out;
  }
  out.version = version;

  // Codewords in placement order (§7.7.3), unmasked, with the least
  // reliability of their modules and the sum of their modules' doubt
  // (1 - reliability, reliabilities above 1 counted as 1).
  const BlockSpec& spec = kBlocks[version - 1][int(out.level)];
  const int n_blocks = spec.count1 + spec.count2;
  const int total = spec.count1 * spec.total1 + spec.count2 * spec.total2;
  std::vector<std::uint8_t> stream;
  std::vector<float> stream_rel, stream_doubt;
  stream.reserve(size_t(total));
  {
    int bits = 0, current = 0;
    float rel = 1e30f, doubt = 0;
    bool up = true;
    for (int j = N - 1; j > 0 && int(stream.size()) < total; j -= 2) {
      if (j == 6) --j;
      for (int count = 0; count < N && int(stream.size()) < total; ++count) {
        const int i = up ? N - 1 - count : count;
        for (int col = 0; col < 2; ++col) {
          const int c = j - col;
          if (IsFunction(N, version, i, c)) continue;
          current = (current << 1) | (dark(i, c) ^ (Masked(out.mask, i, c) ? 1 : 0));
          if (have_rel) {
            const float q = reliability.at<float>(i, c);
            rel = std::min(rel, q);
            doubt += 1 - std::clamp(q, 0.0f, 1.0f);
          }
          if (++bits == 8) {
            stream.push_back(std::uint8_t(current));
            stream_rel.push_back(have_rel ? rel : 1e30f);
            stream_doubt.push_back(doubt);
            bits = 0;
            current = 0;
            rel = 1e30f;
            doubt = 0;
            if (int(stream.size()) == total) break;
          }
        }
      }
      up = !up;
    }
  }
  if (int(stream.size()) != total) {
    out.error = "too few codewords";
    return out;
  }

  // De-interleave (§7.6): data codewords round-robin over the blocks (the
  // shorter blocks come first and run out first), then the check codewords.
  struct Block {
    std::vector<std::uint8_t> cw;
    std::vector<float> rel, doubt;
    int data = 0;
  };
  std::vector<Block> blocks(static_cast<size_t>(n_blocks));
  for (int b = 0; b < n_blocks; ++b) {
    const bool first = b < spec.count1;
    blocks[b].cw.resize(size_t(first ? spec.total1 : spec.total2));
    blocks[b].rel.resize(blocks[b].cw.size());
    blocks[b].doubt.resize(blocks[b].cw.size());
    blocks[b].data = first ? spec.data1 : spec.data2;
  }
  const int ec = spec.total1 - spec.data1;  // the same for both sizes
  {
    int k = 0;
    const int max_data = std::max(spec.data1, spec.data2);
    for (int i = 0; i < max_data; ++i)
      for (Block& b : blocks)
        if (i < b.data) {
          b.cw[i] = stream[k];
          b.doubt[i] = stream_doubt[k];
          b.rel[i] = stream_rel[k++];
        }
    for (int i = 0; i < ec; ++i)
      for (Block& b : blocks) {
        b.cw[b.data + i] = stream[k];
        b.doubt[b.data + i] = stream_doubt[k];
        b.rel[b.data + i] = stream_rel[k++];
      }
  }

  // Each block: errors only first; then the least reliable codewords erased,
  // in growing numbers (only candidates below erasure_reliability), ranked by
  // their least reliable module; if that fails, ranked by their summed doubt.
  // The two rankings disagree where many codewords have one unsure module: an
  // occluder's edge or blur leaves a single grey module in a codeword that
  // is right, while a codeword under the occluder has all eight unsure, and
  // a tie on the least reliability (both 0) is then broken by stream order,
  // which can spend the erasures on the wrong ones. `known`
  // (data codeword index -> value, -1 = unknown, over all blocks' data in
  // stream order) fixes codewords a stream hypothesis determines.
  const int standard_spare =
      std::max(options.min_spare_check_symbols, ProtectionSymbols(version, out.level));
  auto decode_blocks = [&](int spare, const std::vector<int>* known, QrDecodeResult* res) {
    std::vector<std::uint8_t> data;
    bool corrected = false;
    int data_offset = 0;
    res->corrected_errors = 0;
    res->erasures = 0;
    for (Block& b : blocks) {
      const int n = int(b.cw.size());
      std::vector<std::uint8_t> read = b.cw;
      std::vector<bool> fixed(size_t(n), false);
      if (known) {
        for (int i = 0; i < b.data; ++i) {
          const int v = (*known)[size_t(data_offset + i)];
          if (v >= 0) {
            read[size_t(i)] = std::uint8_t(v);
            fixed[size_t(i)] = true;
          }
        }
      }
      std::vector<std::uint8_t> work = read;
      int errors = qr_internal::DecodeReedSolomon(work.data(), n, ec, nullptr, 0, spare);
      int used_erasures = 0;
      if (errors < 0 && have_rel) {
        std::vector<int> order;
        for (int i = 0; i < n; ++i)
          if (!fixed[size_t(i)] && b.rel[i] < options.erasure_reliability) order.push_back(i);
        std::stable_sort(order.begin(), order.end(),
                         [&](int a, int c) { return b.rel[a] < b.rel[c]; });
        const int max_f = std::min(int(order.size()), ec - spare);
        auto try_order = [&]() {
          for (int f = 1; f <= max_f && errors < 0; ++f) {
            work = read;
            errors = qr_internal::DecodeReedSolomon(work.data(), n, ec, order.data(), f, spare);
            if (errors >= 0) used_erasures = f;
          }
        };
        try_order();
        if (errors < 0 && max_f > 1) {
          const std::vector<int> by_least = order;
          std::stable_sort(order.begin(), order.end(),
                           [&](int a, int c) { return b.doubt[a] > b.doubt[c]; });
          // Only the erasure sets the first ranking did not already try.
          bool same = true;
          for (int f = 0; f < max_f && same; ++f) same = order[size_t(f)] == by_least[size_t(f)];
          if (!same) try_order();
        }
      }
      if (errors < 0) {
        res->error = "Reed-Solomon: too many errors";
        return false;
      }
      // The corrected codeword must keep the fixed values (it does unless the
      // hypothesis contradicts the check symbols, which then fails above).
      res->corrected_errors += errors;
      res->erasures += used_erasures;
      for (int i = 0; i < n; ++i) corrected |= work[i] != b.cw[i];
      data.insert(data.end(), work.begin(), work.begin() + b.data);
      data_offset += b.data;
    }
    if (!ParseSegments(data, corrected, &res->text, &res->error)) {
      res->text.clear();
      return false;
    }
    return true;
  };
  if (decode_blocks(standard_spare, nullptr, &out)) {
    out.ok = true;
    return out;
  }
  // Stream hypotheses (QrDecodeOptions::assumed_byte_counts): the codewords a
  // single byte-mode segment of that length fixes, and with accept_text the
  // spare relaxed to min_spare_with_accepted_text.
  const std::string first_error = out.error;
  const int data_total = spec.count1 * spec.data1 + spec.count2 * spec.data2;
  std::vector<std::vector<int>> hypotheses;
  for (int count : options.assumed_byte_counts) {
    std::vector<int> known;
    if (KnownByteModeCodewords(version, data_total, count, options.known_byte_bits, &known)) {
      hypotheses.push_back(std::move(known));
    }
  }
  for (const std::vector<int>& known : hypotheses) {
    QrDecodeResult r = out;
    if (decode_blocks(standard_spare, &known, &r)) {
      r.ok = true;
      r.error.clear();
      return r;
    }
  }
  if (options.accept_text && options.min_spare_with_accepted_text < standard_spare) {
    const int relaxed = std::max(0, options.min_spare_with_accepted_text);
    std::vector<const std::vector<int>*> tries = {nullptr};
    for (const std::vector<int>& known : hypotheses) tries.push_back(&known);
    for (const std::vector<int>* known : tries) {
      QrDecodeResult r = out;
      if (decode_blocks(relaxed, known, &r) && options.accept_text(r.text)) {
        r.ok = true;
        r.error.clear();
        return r;
      }
    }
  }
  out.error = first_error;
  out.text.clear();
  return out;
}

}  // namespace vsgrasp
