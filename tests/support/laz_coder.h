#pragma once

// The coding side of LASzip's entropy coder, for the test-only LAZ encoders
// (laz_encoder.cc, laz_encoder14.cc): the arithmetic encoder, the integer
// compressor and the streaming median, mirrors of core/io/laz_entropy.h and
// core/io/laz_decoder.cc. Not for production use.

#include <array>
#include <cstdint>
#include <cstring>
#include <string>

#include "core/io/laz_entropy.h"

namespace vantage::testing::lazenc {

using io::laz::BitModel;
using io::laz::IntegerModels;
using io::laz::kBitLengthShift;
using io::laz::kMaxLength;
using io::laz::kMinLength;
using io::laz::kSymLengthShift;
using io::laz::SymbolModel;

// Arithmetic encoder (the mirror of laz::ArithmeticDecoder) writing into a
// growing buffer, so a carry can run back through everything written.
class Encoder {
 public:
  Encoder() = default;
  void EncodeBit(BitModel& m, uint32_t bit) {
    const uint32_t x = m.bit_0_prob * (length_ >> kBitLengthShift);
    if (bit == 0) {
      length_ = x;
      ++m.bit_0_count;
    } else {
      Add(x);
      length_ -= x;
    }
    if (length_ < kMinLength) Renorm();
    if (--m.bits_until_update == 0) m.Update();
  }
  void EncodeSymbol(SymbolModel& m, uint32_t sym) {
    uint32_t x;
    if (sym == m.symbols() - 1) {
      x = m.distribution(sym) * (length_ >> kSymLengthShift);
      Add(x);
      length_ -= x;
    } else {
      length_ >>= kSymLengthShift;
      x = m.distribution(sym) * length_;
      Add(x);
      length_ = m.distribution(sym + 1) * length_ - x;
    }
    if (length_ < kMinLength) Renorm();
    m.Count(sym);
  }
  void WriteBits(uint32_t bits, uint32_t sym) {
    if (bits > 19) {
      WriteShort(sym & 0xFFFF);
      sym >>= 16;
      bits -= 16;
    }
    Add(sym * (length_ >>= bits));
    if (length_ < kMinLength) Renorm();
  }
  void WriteShort(uint32_t sym) {
    Add(sym * (length_ >>= 16));
    if (length_ < kMinLength) Renorm();
  }
  void WriteInt(uint32_t v) {
    WriteShort(v & 0xFFFF);
    WriteShort(v >> 16);
  }
  // Flushes the final bytes plus the padding the decoder reads ahead.
  std::string Done() {
    const uint32_t init_base = base_;
    bool another_byte = true;
    if (length_ > 2 * kMinLength) {
      base_ += kMinLength;
      length_ = kMinLength >> 1;
    } else {
      base_ += kMinLength >> 1;
      length_ = kMinLength >> 9;
      another_byte = false;
    }
    if (init_base > base_) Carry();
    Renorm();
    out_.push_back(0);
    out_.push_back(0);
    if (another_byte) out_.push_back(0);
    return std::move(out_);
  }

 private:
  void Add(uint32_t x) {
    const uint32_t init_base = base_;
    base_ += x;
    if (init_base > base_) Carry();
  }
  void Carry() {
    size_t i = out_.size();
    while (i > 0 && static_cast<uint8_t>(out_[i - 1]) == 0xFF) {
      out_[--i] = 0;
    }
    if (i > 0) out_[i - 1] = static_cast<char>(out_[i - 1] + 1);
  }
  void Renorm() {
    do {
      out_.push_back(static_cast<char>(base_ >> 24));
      base_ <<= 8;
    } while ((length_ <<= 8) < kMinLength);
  }

  uint32_t base_ = 0, length_ = kMaxLength;
  std::string out_;
};

// Encoding side of the integer compressor (LASzip writeCorrector).
class IntegerCompressor {
 public:
  IntegerCompressor(uint32_t bits = 16, uint32_t contexts = 1)
      : m_(bits, contexts) {}
  void Init() { m_.Init(); }
  uint32_t k() const { return m_.k_; }
  void Compress(Encoder& enc, int32_t pred, int32_t real,
                uint32_t context = 0) {
    int64_t corr = int64_t{real} - pred;
    if (m_.corr_range_ != 0) {
      const int64_t range = m_.corr_range_;
      const int64_t lo = m_.corr_min_, hi = lo + range - 1;
      if (corr < lo) corr += range;
      if (corr > hi) corr -= range;
    } else {
      corr = static_cast<int32_t>(static_cast<uint32_t>(corr));
    }
    const int64_t c = corr;
    uint64_t c1 =
        c <= 0 ? static_cast<uint64_t>(-c) : static_cast<uint64_t>(c - 1);
    uint32_t k = 0;
    while (c1) {
      c1 >>= 1;
      ++k;
    }
    m_.k_ = k;
    enc.EncodeSymbol(m_.KModel(context), k);
    if (k == 0) {
      enc.EncodeBit(m_.bit_, static_cast<uint32_t>(c));
      return;
    }
    const uint32_t v =
        static_cast<uint32_t>(c < 0 ? c + ((int64_t{1} << k) - 1) : c - 1);
    if (k <= IntegerModels::kBitsHigh) {
      enc.EncodeSymbol(m_.Corrector(k), v);
    } else {
      const uint32_t k1 = k - IntegerModels::kBitsHigh;
      enc.EncodeSymbol(m_.Corrector(k), v >> k1);
      enc.WriteBits(k1, v & ((1u << k1) - 1));
    }
  }

 private:
  IntegerModels m_;
};

class Median5 {
 public:
  void Init() {
    v_.fill(0);
    high_ = true;
  }
  int32_t Get() const { return v_[2]; }
  // Same update as the decoder's (kept separate: the encoder is a mirror,
  // not a caller, of the code it tests).
  void Add(int32_t x) {
    auto& v = v_;
    if (high_) {
      if (x < v[2]) {
        v[4] = v[3];
        v[3] = v[2];
        if (x < v[0]) {
          v[2] = v[1];
          v[1] = v[0];
          v[0] = x;
        } else if (x < v[1]) {
          v[2] = v[1];
          v[1] = x;
        } else {
          v[2] = x;
        }
      } else {
        if (x < v[3]) {
          v[4] = v[3];
          v[3] = x;
        } else {
          v[4] = x;
        }
        high_ = false;
      }
    } else {
      if (v[2] < x) {
        v[0] = v[1];
        v[1] = v[2];
        if (v[4] < x) {
          v[2] = v[3];
          v[3] = v[4];
          v[4] = x;
        } else if (v[3] < x) {
          v[2] = v[3];
          v[3] = x;
        } else {
          v[2] = x;
        }
      } else {
        if (v[1] < x) {
          v[0] = v[1];
          v[1] = x;
        } else {
          v[0] = x;
        }
        high_ = true;
      }
    }
  }

 private:
  std::array<int32_t, 5> v_{};
  bool high_ = true;
};

inline uint8_t Fold(int32_t v) { return static_cast<uint8_t>(v); }
inline int32_t Clamp255(int32_t v) { return v < 0 ? 0 : (v > 255 ? 255 : v); }

// RGB12 v2 / the RGB layer of RGB14 v3 (one instance per scanner channel
// for v3).
class RgbEncoder {
 public:
  RgbEncoder() : used_(128) {
    for (auto& m : diff_) m = SymbolModel(256);
  }
  void Init(const char* item) {
    used_.Init();
    for (auto& m : diff_) m.Init();
    std::memcpy(last_, item, 6);
  }
  const uint16_t* last() const { return last_; }
  uint16_t* mutable_last() { return last_; }
  void Write(Encoder& enc, const char* item) { Write(enc, item, last_); }
  // With another context's last item (LASzip v3's stale context switch).
  void Write(Encoder& enc, const char* item, uint16_t* last) {
    uint16_t c[3];
    std::memcpy(c, item, 6);
    const uint16_t* l = last;
    uint32_t sym = 0;
    for (int i = 0; i < 3; ++i) {
      sym |= ((l[i] & 0xFF) != (c[i] & 0xFF)) << (2 * i);
      sym |= ((l[i] & 0xFF00) != (c[i] & 0xFF00)) << (2 * i + 1);
    }
    sym |= (c[0] != c[1] || c[0] != c[2]) << 6;
    enc.EncodeSymbol(used_, sym);
    int32_t diff_l = 0, diff_h = 0;
    if (sym & 1) {
      diff_l = (c[0] & 0xFF) - (l[0] & 0xFF);
      enc.EncodeSymbol(diff_[0], Fold(diff_l));
    }
    if (sym & 2) {
      diff_h = (c[0] >> 8) - (l[0] >> 8);
      enc.EncodeSymbol(diff_[1], Fold(diff_h));
    }
    if (sym & 64) {
      if (sym & 4) {
        enc.EncodeSymbol(
            diff_[2], Fold((c[1] & 0xFF) - Clamp255(diff_l + (l[1] & 0xFF))));
      }
      if (sym & 16) {
        diff_l = (diff_l + (c[1] & 0xFF) - (l[1] & 0xFF)) / 2;
        enc.EncodeSymbol(
            diff_[4], Fold((c[2] & 0xFF) - Clamp255(diff_l + (l[2] & 0xFF))));
      }
      if (sym & 8) {
        enc.EncodeSymbol(diff_[3],
                         Fold((c[1] >> 8) - Clamp255(diff_h + (l[1] >> 8))));
      }
      if (sym & 32) {
        diff_h = (diff_h + (c[1] >> 8) - (l[1] >> 8)) / 2;
        enc.EncodeSymbol(diff_[5],
                         Fold((c[2] >> 8) - Clamp255(diff_h + (l[2] >> 8))));
      }
    }
    std::memcpy(last, c, 6);
  }

 private:
  SymbolModel used_;
  std::array<SymbolModel, 6> diff_;
  uint16_t last_[3] = {};
};

// The chunk of the layered (LAS 1.4) encoder, laz_encoder14.cc: raw first
// record, point count, layer sizes, layers.
// `version` 3 or 4: the item version, which decides the context switch of
// the items after POINT14 (see LastContext in core/io/laz_decoder.cc).
std::string EncodeLayeredChunk(const char* records, size_t n, int format,
                               size_t record_length, int version);

}  // namespace vantage::testing::lazenc
