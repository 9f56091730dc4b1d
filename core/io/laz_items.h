#pragma once

// Internal to core/io (not part of vantage's API): the LASzip item
// decoders behind LazPointDecoder (laz_decoder.h) and what they share.
// laz_items.cc holds the chunked (point formats 0-3, v2) items,
// laz_items14.cc the layered (formats 6-8, v3/v4) ones. Written from the
// LASzip specification; see docs/laz.md.
//
// Not thread safe; one instance per decoder.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>

#include "core/io/laz_decoder.h"
#include "core/io/laz_entropy.h"

namespace vantage::io::laz {

template <typename T>
inline T Get(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}
template <typename T>
inline void Put(uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof(T));
}

// Bytes a valid stream may leave unread after its last symbol: LASzip's
// decoder reads all of them; 2 allows for an encoder that pads one more.
constexpr size_t kMaxUnreadAtChunkEnd = 2;

inline uint8_t Fold(int32_t v) { return static_cast<uint8_t>(v); }
inline int32_t Clamp255(int32_t v) { return v < 0 ? 0 : (v > 255 ? 255 : v); }

// A lazily created model: LASzip creates some models on first use and
// re-initialises all existing ones at every chunk start, which is the same
// as starting every chunk without them.
class LazyModel {
 public:
  SymbolModel& Get(uint32_t symbols) {
    if (!m_) m_.emplace(symbols);
    return *m_;
  }
  void Reset() { m_.reset(); }

 private:
  std::optional<SymbolModel> m_;
};

// Running median of the last five values (LASzip StreamingMedian5), the
// prediction of x/y differences.
class Median5 {
 public:
  void Init() {
    v_.fill(0);
    high_ = true;
  }
  int32_t Get() const { return v_[2]; }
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

// Return "level" (how deep in the pulse): |n - r|, capped at 7 for v3.
inline uint32_t ReturnLevel(uint32_t n, uint32_t r, uint32_t cap) {
  const uint32_t d = n > r ? n - r : r - n;
  return d < cap ? d : cap;
}

// ---------------------------------------------------------------------------
// GPS time (GPSTIME11 v2 and the POINT14 v3 gps layer). Up to four
// interleaved time sequences (e.g. several scanner mirrors), each predicted
// from its last difference times a small multiplier.

constexpr int32_t kGpsMulti = 500;
constexpr int32_t kGpsMultiMinus = -10;

class GpsTimeDecoder {
 public:
  // v2 has an explicit "unchanged" code; v3 signals changes in the point
  // layer instead and drops it (one symbol fewer in each model).
  explicit GpsTimeDecoder(bool v2)
      : v2_(v2), multi_(v2 ? 516 : 515), zero_diff_(v2 ? 6 : 5), ic_(32, 9) {}

  void Init(uint64_t first) {
    last_ = next_ = 0;
    diff_.fill(0);
    extreme_.fill(0);
    time_ = {first, 0, 0, 0};
    multi_.Init();
    zero_diff_.Init();
    ic_.Init();
  }
  uint64_t time() const { return time_[last_]; }

  void Read(ArithmeticDecoder& dec) {
    const int32_t offset = v2_ ? 1 : 0;
    const int32_t code_full = kGpsMulti - kGpsMultiMinus + 1 + offset;
    // A valid stream switches sequence at most once per point.
    for (int attempt = 0; attempt < 2; ++attempt) {
      if (diff_[last_] == 0) {
        const int32_t t =
            static_cast<int32_t>(dec.DecodeSymbol(zero_diff_)) - offset;
        if (t < 0) return;  // v2: unchanged
        if (t == 0) {
          diff_[last_] = ic_.Decompress(dec, 0, 0);
          time_[last_] += static_cast<uint64_t>(int64_t{diff_[last_]});
          extreme_[last_] = 0;
          return;
        }
        if (t == 1) {
          ReadFull(dec);
          return;
        }
        last_ = (last_ + static_cast<uint32_t>(t - 1)) & 3;
        continue;
      }
      const int32_t multi = static_cast<int32_t>(dec.DecodeSymbol(multi_));
      if (multi == 1) {
        time_[last_] += static_cast<uint64_t>(
            int64_t{ic_.Decompress(dec, diff_[last_], 1)});
        extreme_[last_] = 0;
        return;
      }
      if (multi < code_full - offset) {
        time_[last_] +=
            static_cast<uint64_t>(int64_t{ReadMultiplied(dec, multi)});
        return;
      }
      if (multi < code_full) return;  // v2: 511 = unchanged
      if (multi == code_full) {
        ReadFull(dec);
        return;
      }
      last_ = (last_ + static_cast<uint32_t>(multi - code_full)) & 3;
    }
    dec.MarkCorrupt();
  }

 private:
  static int32_t Times(int32_t a, int32_t b) {
    return static_cast<int32_t>(static_cast<uint32_t>(a) *
                                static_cast<uint32_t>(b));
  }
  void CountExtreme(int32_t d) {
    if (++extreme_[last_] > 3) {
      diff_[last_] = d;
      extreme_[last_] = 0;
    }
  }
  int32_t ReadMultiplied(ArithmeticDecoder& dec, int32_t multi) {
    int32_t d;
    if (multi == 0) {
      d = ic_.Decompress(dec, 0, 7);
      CountExtreme(d);
    } else if (multi < kGpsMulti) {
      d = ic_.Decompress(dec, Times(multi, diff_[last_]), multi < 10 ? 2 : 3);
    } else if (multi == kGpsMulti) {
      d = ic_.Decompress(dec, Times(kGpsMulti, diff_[last_]), 4);
      CountExtreme(d);
    } else {
      const int32_t m = kGpsMulti - multi;
      if (m > kGpsMultiMinus) {
        d = ic_.Decompress(dec, Times(m, diff_[last_]), 5);
      } else {
        d = ic_.Decompress(dec, Times(kGpsMultiMinus, diff_[last_]), 6);
        CountExtreme(d);
      }
    }
    return d;
  }
  // A new sequence: the high 32 bits predicted from the current one, the
  // low 32 raw.
  void ReadFull(ArithmeticDecoder& dec) {
    next_ = (next_ + 1) & 3;
    const int32_t high = ic_.Decompress(
        dec, static_cast<int32_t>(static_cast<uint32_t>(time_[last_] >> 32)),
        8);
    time_[next_] = (static_cast<uint64_t>(static_cast<uint32_t>(high)) << 32) |
                   dec.ReadInt();
    last_ = next_;
    diff_[last_] = 0;
    extreme_[last_] = 0;
  }

  bool v2_;
  SymbolModel multi_, zero_diff_;
  IntegerDecompressor ic_;
  uint32_t last_ = 0, next_ = 0;
  std::array<uint64_t, 4> time_{};
  std::array<int32_t, 4> diff_{};
  std::array<int32_t, 4> extreme_{};
};

// ---------------------------------------------------------------------------
// RGB (RGB12 v2 and RGB14 v3 share the bitstream): which of the six bytes
// changed, then each changed byte relative to a prediction from the red
// channel's change.

struct RgbModels {
  RgbModels() : used(128) {
    for (auto& m : diff) m = SymbolModel(256);
  }
  void Init() {
    used.Init();
    for (auto& m : diff) m.Init();
  }
  SymbolModel used;
  std::array<SymbolModel, 6> diff;
};

// Decodes one RGB triple (three little-endian u16) predicted from `last`.
void DecodeRgb(ArithmeticDecoder& dec, RgbModels& m, const uint16_t* last,
               uint16_t* out);

// ---------------------------------------------------------------------------
// Item decoders. Init receives the chunk's first (raw) record slice of the
// item; Read writes the item's bytes of the next record. `context` is the
// scanner channel the POINT14 item selects for the items after it.

class ItemDecoder {
 public:
  virtual ~ItemDecoder() = default;
  virtual void Init(const uint8_t* item, uint32_t* context) = 0;
  virtual void Read(uint8_t* item, uint32_t* context) = 0;
  // Layered items: number of layers, then the byte span of each.
  virtual int layer_count() const { return 0; }
  virtual void SetLayer(int, const uint8_t*, size_t) {}
  virtual bool failed() const { return false; }
  // Layered items: the most bytes any active layer left unread.
  virtual size_t max_unread() const { return 0; }
};

// The decoder of one chunked (v2) item, all sharing `dec`; nullptr for a
// type that is not one.
std::unique_ptr<ItemDecoder> MakeChunkedItemDecoder(const LazItem& item,
                                                    ArithmeticDecoder* dec);
// The decoder of one layered (v3/v4) item; nullptr for a type that is not
// one.
std::unique_ptr<ItemDecoder> MakeLayeredItemDecoder(const LazItem& item);

// "POINT10", "RGB14", ... for messages.
const char* ItemName(uint16_t type);

}  // namespace vantage::io::laz
