#include "core/io/laz_decoder.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <filesystem>
#include <optional>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/io/laz_entropy.h"

namespace vantage::io {

namespace {

using laz::ArithmeticDecoder;
using laz::IntegerDecompressor;
using laz::SymbolModel;

static_assert(std::endian::native == std::endian::little,
              "LAZ decoder assumes little-endian");

template <typename T>
T Get(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}
template <typename T>
void Put(uint8_t* p, T v) {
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

// Context tables of the POINT10 v2 item (laszip_common_v2.hpp): a context
// per (number of returns n, return number r), with "impossible" pairs mapped
// to further contexts because real files have them.
constexpr uint8_t kReturnMap[8][8] = {
    {15, 14, 13, 12, 11, 10, 9, 8},  {14, 0, 1, 3, 6, 10, 10, 9},
    {13, 1, 2, 4, 7, 11, 11, 10},    {12, 3, 4, 5, 8, 12, 12, 11},
    {11, 6, 7, 8, 9, 13, 13, 12},    {10, 10, 11, 12, 13, 14, 14, 13},
    {9, 10, 11, 12, 13, 14, 15, 14}, {8, 9, 10, 11, 12, 13, 14, 15}};
// The POINT14 v3 map (laszip_common_v3.hpp, number_return_map_6ctx).
constexpr uint8_t kReturnMap6[16][16] = {
    {0, 1, 2, 3, 4, 5, 3, 4, 4, 5, 5, 5, 5, 5, 5, 5},
    {1, 0, 1, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3},
    {2, 1, 2, 4, 4, 4, 4, 4, 4, 4, 4, 3, 3, 3, 3, 3},
    {3, 3, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {5, 3, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {3, 3, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4},
    {5, 3, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4},
    {5, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 4, 4, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5}};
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

void DecodeRgb(ArithmeticDecoder& dec, RgbModels& m, const uint16_t* last,
               uint16_t* out) {
  const uint32_t sym = dec.DecodeSymbol(m.used);
  auto corr = [&](int i) {
    return static_cast<int32_t>(dec.DecodeSymbol(m.diff[i]));
  };
  out[0] = (sym & 1) ? Fold(corr(0) + (last[0] & 0xFF)) : (last[0] & 0xFF);
  out[0] |= (sym & 2)
                ? static_cast<uint16_t>(Fold(corr(1) + (last[0] >> 8)) << 8)
                : (last[0] & 0xFF00);
  if (sym & (1 << 6)) {
    int32_t diff = (out[0] & 0xFF) - (last[0] & 0xFF);
    out[1] = (sym & 4) ? Fold(corr(2) + Clamp255(diff + (last[1] & 0xFF)))
                       : (last[1] & 0xFF);
    if (sym & 16) {
      const int32_t c = corr(4);
      diff = (diff + ((out[1] & 0xFF) - (last[1] & 0xFF))) / 2;
      out[2] = Fold(c + Clamp255(diff + (last[2] & 0xFF)));
    } else {
      out[2] = last[2] & 0xFF;
    }
    diff = (out[0] >> 8) - (last[0] >> 8);
    if (sym & 8) {
      out[1] |= static_cast<uint16_t>(
          Fold(corr(3) + Clamp255(diff + (last[1] >> 8))) << 8);
    } else {
      out[1] |= last[1] & 0xFF00;
    }
    if (sym & 32) {
      const int32_t c = corr(5);
      diff = (diff + ((out[1] >> 8) - (last[1] >> 8))) / 2;
      out[2] |=
          static_cast<uint16_t>(Fold(c + Clamp255(diff + (last[2] >> 8))) << 8);
    } else {
      out[2] |= last[2] & 0xFF00;
    }
  } else {
    out[1] = out[0];
    out[2] = out[0];
  }
}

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

class Point10V2 final : public ItemDecoder {
 public:
  explicit Point10V2(ArithmeticDecoder* dec)
      : dec_(*dec),
        changed_(64),
        ic_intensity_(16, 4),
        ic_point_source_(16, 1),
        ic_dx_(32, 2),
        ic_dy_(32, 22),
        ic_z_(32, 20) {
    scan_angle_[0] = SymbolModel(256);
    scan_angle_[1] = SymbolModel(256);
  }
  void Init(const uint8_t* item, uint32_t*) override {
    for (int i = 0; i < 16; ++i) {
      dx_median_[i].Init();
      dy_median_[i].Init();
      last_intensity_[i] = 0;
      last_height_[i / 2] = 0;
    }
    changed_.Init();
    ic_intensity_.Init();
    scan_angle_[0].Init();
    scan_angle_[1].Init();
    ic_point_source_.Init();
    for (int i = 0; i < 256; ++i) {
      bit_byte_[i].Reset();
      classification_[i].Reset();
      user_data_[i].Reset();
    }
    ic_dx_.Init();
    ic_dy_.Init();
    ic_z_.Init();
    std::memcpy(last_, item, 20);
    last_[12] = last_[13] = 0;  // LASzip starts the intensity at zero
  }
  void Read(uint8_t* item, uint32_t*) override {
    ArithmeticDecoder& dec = dec_;
    const uint32_t changed = dec.DecodeSymbol(changed_);
    if (changed & 32) last_[14] = Sym(bit_byte_[last_[14]]);
    const uint32_t r = last_[14] & 7, n = (last_[14] >> 3) & 7;
    const uint32_t m = kReturnMap[n][r], l = ReturnLevel(n, r, 7);
    if (changed & 16) {
      const auto v = static_cast<uint16_t>(
          ic_intensity_.Decompress(dec, last_intensity_[m], m < 3 ? m : 3));
      last_intensity_[m] = v;
      Put<uint16_t>(last_ + 12, v);
    } else if (changed != 0) {
      Put<uint16_t>(last_ + 12, last_intensity_[m]);
    }
    if (changed & 8) last_[15] = Sym(classification_[last_[15]]);
    if (changed & 4) {
      const int32_t v = static_cast<int32_t>(
          dec.DecodeSymbol(scan_angle_[(last_[14] >> 6) & 1]));
      last_[16] = Fold(v + last_[16]);
    }
    if (changed & 2) last_[17] = Sym(user_data_[last_[17]]);
    if (changed & 1) {
      Put<uint16_t>(last_ + 18,
                    static_cast<uint16_t>(ic_point_source_.Decompress(
                        dec, Get<uint16_t>(last_ + 18))));
    }
    // x, y, z: residuals of medians / last heights, contexts from the bit
    // lengths of the previous residuals (LASzip POINT10 v2).
    const int32_t dx = ic_dx_.Decompress(dec, dx_median_[m].Get(), n == 1);
    Put<int32_t>(
        last_, static_cast<int32_t>(static_cast<uint32_t>(Get<int32_t>(last_)) +
                                    static_cast<uint32_t>(dx)));
    dx_median_[m].Add(dx);
    uint32_t k = ic_dx_.k();
    const int32_t dy = ic_dy_.Decompress(dec, dy_median_[m].Get(),
                                         (n == 1) + (k < 20 ? (k & ~1u) : 20));
    Put<int32_t>(last_ + 4, static_cast<int32_t>(
                                static_cast<uint32_t>(Get<int32_t>(last_ + 4)) +
                                static_cast<uint32_t>(dy)));
    dy_median_[m].Add(dy);
    k = (ic_dx_.k() + ic_dy_.k()) / 2;
    const int32_t z = ic_z_.Decompress(dec, last_height_[l],
                                       (n == 1) + (k < 18 ? (k & ~1u) : 18));
    Put<int32_t>(last_ + 8, z);
    last_height_[l] = z;
    std::memcpy(item, last_, 20);
  }

 private:
  uint8_t Sym(LazyModel& m) {
    return static_cast<uint8_t>(dec_.DecodeSymbol(m.Get(256)));
  }

  ArithmeticDecoder& dec_;
  SymbolModel changed_;
  IntegerDecompressor ic_intensity_;
  std::array<SymbolModel, 2> scan_angle_;
  IntegerDecompressor ic_point_source_;
  std::array<LazyModel, 256> bit_byte_, classification_, user_data_;
  IntegerDecompressor ic_dx_, ic_dy_, ic_z_;
  std::array<Median5, 16> dx_median_, dy_median_;
  std::array<uint16_t, 16> last_intensity_{};
  std::array<int32_t, 8> last_height_{};
  uint8_t last_[20] = {};
};

class GpsTime11V2 final : public ItemDecoder {
 public:
  explicit GpsTime11V2(ArithmeticDecoder* dec) : dec_(*dec), gps_(true) {}
  void Init(const uint8_t* item, uint32_t*) override {
    gps_.Init(Get<uint64_t>(item));
  }
  void Read(uint8_t* item, uint32_t*) override {
    gps_.Read(dec_);
    Put<uint64_t>(item, gps_.time());
  }

 private:
  ArithmeticDecoder& dec_;
  GpsTimeDecoder gps_;
};

class Rgb12V2 final : public ItemDecoder {
 public:
  explicit Rgb12V2(ArithmeticDecoder* dec) : dec_(*dec) {}
  void Init(const uint8_t* item, uint32_t*) override {
    m_.Init();
    std::memcpy(last_, item, 6);
  }
  void Read(uint8_t* item, uint32_t*) override {
    uint16_t out[3];
    DecodeRgb(dec_, m_, last_, out);
    std::memcpy(item, out, 6);
    std::memcpy(last_, out, 6);
  }

 private:
  ArithmeticDecoder& dec_;
  RgbModels m_;
  uint16_t last_[3] = {};
};

class ByteV2 final : public ItemDecoder {
 public:
  ByteV2(ArithmeticDecoder* dec, size_t n)
      : dec_(*dec), models_(n, SymbolModel(256)), last_(n) {}
  void Init(const uint8_t* item, uint32_t*) override {
    for (auto& m : models_) m.Init();
    std::memcpy(last_.data(), item, last_.size());
  }
  void Read(uint8_t* item, uint32_t*) override {
    for (size_t i = 0; i < last_.size(); ++i) {
      last_[i] =
          Fold(last_[i] + static_cast<int32_t>(dec_.DecodeSymbol(models_[i])));
      item[i] = last_[i];
    }
  }

 private:
  ArithmeticDecoder& dec_;
  std::vector<SymbolModel> models_;
  std::vector<uint8_t> last_;
};

// ---------------------------------------------------------------------------
// Layered POINT14 v3 (LAS 1.4 formats 6-8). Each attribute group has its
// own arithmetic-coded layer per chunk; an empty layer means "unchanged in
// this chunk". Models are kept per scanner channel (four contexts).

struct Point14 {
  int32_t x, y, z;
  uint16_t intensity;
  uint8_t return_number, number_of_returns, class_flags, scanner_channel,
      scan_direction, edge, classification, user_data;
  int16_t scan_angle;
  uint16_t point_source;
  uint64_t gps;
  bool gps_time_change;

  // LAS 1.4 R15 table 13 (point data record format 6).
  static Point14 Unpack(const uint8_t* p) {
    Point14 q;
    q.x = Get<int32_t>(p);
    q.y = Get<int32_t>(p + 4);
    q.z = Get<int32_t>(p + 8);
    q.intensity = Get<uint16_t>(p + 12);
    q.return_number = p[14] & 0x0F;
    q.number_of_returns = p[14] >> 4;
    q.class_flags = p[15] & 0x0F;
    q.scanner_channel = (p[15] >> 4) & 3;
    q.scan_direction = (p[15] >> 6) & 1;
    q.edge = p[15] >> 7;
    q.classification = p[16];
    q.user_data = p[17];
    q.scan_angle = Get<int16_t>(p + 18);
    q.point_source = Get<uint16_t>(p + 20);
    q.gps = Get<uint64_t>(p + 22);
    q.gps_time_change = false;
    return q;
  }
  void Pack(uint8_t* p) const {
    Put<int32_t>(p, x);
    Put<int32_t>(p + 4, y);
    Put<int32_t>(p + 8, z);
    Put<uint16_t>(p + 12, intensity);
    p[14] = static_cast<uint8_t>(return_number | (number_of_returns << 4));
    p[15] = static_cast<uint8_t>(class_flags | (scanner_channel << 4) |
                                 (scan_direction << 6) | (edge << 7));
    p[16] = classification;
    p[17] = user_data;
    Put<int16_t>(p + 18, scan_angle);
    Put<uint16_t>(p + 20, point_source);
    Put<uint64_t>(p + 22, gps);
  }
};

class Point14V3 final : public ItemDecoder {
 public:
  enum Layer {
    kXY,
    kZ,
    kClass,
    kFlags,
    kIntensity,
    kScanAngle,
    kUserData,
    kPointSource,
    kGps,
    kLayers
  };
  int layer_count() const override { return kLayers; }
  void SetLayer(int i, const uint8_t* data, size_t size) override {
    changed_[i] = size > 0;
    if (i == kXY || size > 0) dec_[i].Init(data, size);
  }
  bool failed() const override {
    for (int i = 0; i < kLayers; ++i) {
      if ((i == kXY || changed_[i]) && dec_[i].overrun()) return true;
    }
    return false;
  }
  size_t max_unread() const override {
    size_t most = 0;
    for (int i = 0; i < kLayers; ++i) {
      if (i == kXY || changed_[i]) most = std::max(most, dec_[i].unread());
    }
    return most;
  }

  void Init(const uint8_t* item, uint32_t* context) override {
    for (auto& c : ctx_) c.unused = true;
    const Point14 p = Point14::Unpack(item);
    current_ = p.scanner_channel;
    *context = current_;
    InitContext(current_, p);
  }

  void Read(uint8_t* item, uint32_t* context) override {
    Context* c = &ctx_[current_];
    ArithmeticDecoder& xy = dec_[kXY];
    // Context of the last return: first (1) / last (2) / gps changed (4).
    uint32_t lpr = c->last.return_number == 1 ? 1 : 0;
    lpr += c->last.return_number >= c->last.number_of_returns ? 2 : 0;
    lpr += c->last.gps_time_change ? 4 : 0;
    const uint32_t changed = xy.DecodeSymbol(c->changed_values[lpr]);
    if (changed & (1 << 6)) {
      const uint32_t diff = xy.DecodeSymbol(c->scanner_channel);
      const uint32_t channel = (current_ + diff + 1) % 4;
      if (ctx_[channel].unused) InitContext(channel, c->last);
      current_ = channel;
      *context = current_;
      c = &ctx_[current_];
      c->last.scanner_channel = static_cast<uint8_t>(channel);
    }
    Point14& last = c->last;
    const bool point_source_change = changed & (1 << 5);
    const bool gps_change = changed & (1 << 4);
    const bool scan_angle_change = changed & (1 << 3);
    const uint32_t last_n = last.number_of_returns;
    const uint32_t last_r = last.return_number;
    uint32_t n = last_n;
    if (changed & (1 << 2)) {
      n = xy.DecodeSymbol(c->number_of_returns[last_n].Get(16));
      last.number_of_returns = static_cast<uint8_t>(n);
    }
    uint32_t r = last_r;
    switch (changed & 3) {
      case 0:
        break;
      case 1:
        r = (last_r + 1) % 16;
        break;
      case 2:
        r = (last_r + 15) % 16;
        break;
      default:
        if (gps_change) {
          r = xy.DecodeSymbol(c->return_number[last_r].Get(16));
        } else {
          r = (last_r + xy.DecodeSymbol(c->return_number_gps_same) + 2) % 16;
        }
    }
    last.return_number = static_cast<uint8_t>(r);
    const uint32_t m = kReturnMap6[n][r];
    const uint32_t l = ReturnLevel(n, r, 7);
    uint32_t cpr = r == 1 ? 1 : 0;
    cpr += r >= n ? 2 : 0;

    const uint32_t mi = (m << 1) | (gps_change ? 1 : 0);
    const int32_t dx = c->ic_dx.Decompress(xy, c->dx_median[mi].Get(), n == 1);
    last.x = static_cast<int32_t>(static_cast<uint32_t>(last.x) +
                                  static_cast<uint32_t>(dx));
    c->dx_median[mi].Add(dx);
    uint32_t k = c->ic_dx.k();
    const int32_t dy = c->ic_dy.Decompress(
        xy, c->dy_median[mi].Get(), (n == 1) + (k < 20 ? (k & ~1u) : 20));
    last.y = static_cast<int32_t>(static_cast<uint32_t>(last.y) +
                                  static_cast<uint32_t>(dy));
    c->dy_median[mi].Add(dy);

    if (changed_[kZ]) {
      k = (c->ic_dx.k() + c->ic_dy.k()) / 2;
      last.z = c->ic_z.Decompress(dec_[kZ], c->last_z[l],
                                  (n == 1) + (k < 18 ? (k & ~1u) : 18));
      c->last_z[l] = last.z;
    }
    if (changed_[kClass]) {
      const uint32_t ccc =
          ((last.classification & 0x1F) << 1) + (cpr == 3 ? 1 : 0);
      last.classification = static_cast<uint8_t>(
          dec_[kClass].DecodeSymbol(c->classification[ccc].Get(256)));
    }
    if (changed_[kFlags]) {
      const uint32_t last_flags =
          (last.edge << 5) | (last.scan_direction << 4) | last.class_flags;
      const uint32_t f =
          dec_[kFlags].DecodeSymbol(c->flags[last_flags].Get(64));
      last.edge = (f >> 5) & 1;
      last.scan_direction = (f >> 4) & 1;
      last.class_flags = f & 0x0F;
    }
    if (changed_[kIntensity]) {
      const uint32_t ii = (cpr << 1) | (gps_change ? 1 : 0);
      const auto v = static_cast<uint16_t>(c->ic_intensity.Decompress(
          dec_[kIntensity], c->last_intensity[ii], cpr));
      c->last_intensity[ii] = v;
      last.intensity = v;
    }
    if (changed_[kScanAngle] && scan_angle_change) {
      last.scan_angle = static_cast<int16_t>(c->ic_scan_angle.Decompress(
          dec_[kScanAngle], last.scan_angle, gps_change ? 1 : 0));
    }
    if (changed_[kUserData]) {
      last.user_data = static_cast<uint8_t>(dec_[kUserData].DecodeSymbol(
          c->user_data[last.user_data / 4].Get(256)));
    }
    if (changed_[kPointSource] && point_source_change) {
      last.point_source = static_cast<uint16_t>(
          c->ic_point_source.Decompress(dec_[kPointSource], last.point_source));
    }
    if (changed_[kGps] && gps_change) {
      c->gps.Read(dec_[kGps]);
      last.gps = c->gps.time();
    }
    last.Pack(item);
    last.gps_time_change = gps_change;
  }

 private:
  struct Context {
    Context()
        : scanner_channel(3),
          return_number_gps_same(13),
          ic_dx(32, 2),
          ic_dy(32, 22),
          ic_z(32, 20),
          ic_intensity(16, 4),
          ic_scan_angle(16, 2),
          ic_point_source(16, 1),
          gps(false) {
      for (auto& m : changed_values) m = SymbolModel(128);
    }
    bool unused = true;
    Point14 last{};
    std::array<SymbolModel, 8> changed_values;
    SymbolModel scanner_channel;
    std::array<LazyModel, 16> number_of_returns, return_number;
    SymbolModel return_number_gps_same;
    IntegerDecompressor ic_dx, ic_dy, ic_z;
    std::array<LazyModel, 64> classification, flags, user_data;
    IntegerDecompressor ic_intensity, ic_scan_angle, ic_point_source;
    GpsTimeDecoder gps;
    std::array<Median5, 12> dx_median, dy_median;
    std::array<int32_t, 8> last_z{};
    std::array<uint16_t, 8> last_intensity{};
  };

  void InitContext(uint32_t i, const Point14& from) {
    Context& c = ctx_[i];
    for (auto& m : c.changed_values) m.Init();
    c.scanner_channel.Init();
    for (auto& m : c.number_of_returns) m.Reset();
    for (auto& m : c.return_number) m.Reset();
    c.return_number_gps_same.Init();
    c.ic_dx.Init();
    c.ic_dy.Init();
    for (auto& m : c.dx_median) m.Init();
    for (auto& m : c.dy_median) m.Init();
    c.ic_z.Init();
    c.last_z.fill(from.z);
    for (auto& m : c.classification) m.Reset();
    for (auto& m : c.flags) m.Reset();
    for (auto& m : c.user_data) m.Reset();
    c.ic_intensity.Init();
    c.last_intensity.fill(from.intensity);
    c.ic_scan_angle.Init();
    c.ic_point_source.Init();
    c.gps.Init(from.gps);
    c.last = from;
    c.last.gps_time_change = false;
    c.unused = false;
  }

  std::array<ArithmeticDecoder, kLayers> dec_;
  std::array<bool, kLayers> changed_{};
  std::array<Context, 4> ctx_;
  uint32_t current_ = 0;
};

// Which context's last item a v3 item predicts from after a scanner
// channel switch: LASzip's v3 readers and writers keep the previous
// channel's last item when the new channel's context is already in use
// (models come from the new one, and the decoded item overwrites the old
// one's last item); v4 (LASzip 3.2+, "fix incorrect context switch") uses
// the new channel's. POINT14 itself is the same in v3 and v4.
inline uint32_t LastContext(bool v3, bool was_unused, uint32_t from,
                            uint32_t to) {
  return v3 && !was_unused ? from : to;
}

// RGB14 and RGBNIR14 (v3/v4): the RGB layer as RGB12, NIR as two bytes.
class Rgb14V3 final : public ItemDecoder {
 public:
  Rgb14V3(bool nir, uint16_t version) : nir_(nir), v3_(version == 3) {}
  int layer_count() const override { return nir_ ? 2 : 1; }
  void SetLayer(int i, const uint8_t* data, size_t size) override {
    changed_[i] = size > 0;
    if (size > 0) dec_[i].Init(data, size);
  }
  bool failed() const override {
    return (changed_[0] && dec_[0].overrun()) ||
           (changed_[1] && dec_[1].overrun());
  }
  size_t max_unread() const override {
    return std::max(changed_[0] ? dec_[0].unread() : 0,
                    changed_[1] ? dec_[1].unread() : 0);
  }
  void Init(const uint8_t* item, uint32_t* context) override {
    for (auto& c : ctx_) c.unused = true;
    current_ = *context;
    InitContext(current_, item);
  }
  void Read(uint8_t* item, uint32_t* context) override {
    uint32_t last_ctx = current_;
    if (current_ != *context) {
      const uint32_t from = current_;
      current_ = *context;
      const bool unused = ctx_[current_].unused;
      if (unused) {
        uint8_t last[8];
        std::memcpy(last, ctx_[from].last, 8);
        InitContext(current_, last);
      }
      last_ctx = LastContext(v3_, unused, from, current_);
    }
    Context& c = ctx_[current_];
    uint16_t* last = ctx_[last_ctx].last;
    if (changed_[0]) {
      uint16_t out[3];
      DecodeRgb(dec_[0], c.rgb, last, out);
      std::memcpy(last, out, 6);
    }
    if (nir_ && changed_[1]) {
      const uint32_t sym = dec_[1].DecodeSymbol(c.nir_used);
      uint16_t v =
          (sym & 1)
              ? Fold(static_cast<int32_t>(dec_[1].DecodeSymbol(c.nir_diff[0])) +
                     (last[3] & 0xFF))
              : (last[3] & 0xFF);
      v |= (sym & 2) ? static_cast<uint16_t>(
                           Fold(static_cast<int32_t>(
                                    dec_[1].DecodeSymbol(c.nir_diff[1])) +
                                (last[3] >> 8))
                           << 8)
                     : (last[3] & 0xFF00);
      last[3] = v;
    }
    std::memcpy(item, last, nir_ ? 8 : 6);
  }

 private:
  struct Context {
    Context() : nir_used(4), nir_diff{SymbolModel(256), SymbolModel(256)} {}
    bool unused = true;
    RgbModels rgb;
    SymbolModel nir_used;
    std::array<SymbolModel, 2> nir_diff;
    uint16_t last[4] = {};
  };
  void InitContext(uint32_t i, const uint8_t* item) {
    Context& c = ctx_[i];
    c.rgb.Init();
    c.nir_used.Init();
    c.nir_diff[0].Init();
    c.nir_diff[1].Init();
    std::memcpy(c.last, item, nir_ ? 8 : 6);
    c.unused = false;
  }

  bool nir_, v3_;
  std::array<ArithmeticDecoder, 2> dec_;
  std::array<bool, 2> changed_{};
  std::array<Context, 4> ctx_;
  uint32_t current_ = 0;
};

// BYTE14 (v3/v4): extra bytes, one layer per byte.
class Byte14V3 final : public ItemDecoder {
 public:
  Byte14V3(size_t n, uint16_t version)
      : n_(n), v3_(version == 3), dec_(n), changed_(n, false) {
    for (auto& c : ctx_) {
      c.models.assign(n, SymbolModel(256));
      c.last.assign(n, 0);
    }
  }
  int layer_count() const override { return static_cast<int>(n_); }
  void SetLayer(int i, const uint8_t* data, size_t size) override {
    changed_[i] = size > 0;
    if (size > 0) dec_[i].Init(data, size);
  }
  bool failed() const override {
    for (size_t i = 0; i < n_; ++i) {
      if (changed_[i] && dec_[i].overrun()) return true;
    }
    return false;
  }
  size_t max_unread() const override {
    size_t most = 0;
    for (size_t i = 0; i < n_; ++i) {
      if (changed_[i]) most = std::max(most, dec_[i].unread());
    }
    return most;
  }
  void Init(const uint8_t* item, uint32_t* context) override {
    for (auto& c : ctx_) c.unused = true;
    current_ = *context;
    InitContext(current_, item);
  }
  void Read(uint8_t* item, uint32_t* context) override {
    uint32_t last_ctx = current_;
    if (current_ != *context) {
      const uint32_t from = current_;
      current_ = *context;
      const bool unused = ctx_[current_].unused;
      if (unused) {
        const std::vector<uint8_t> last = ctx_[from].last;
        InitContext(current_, last.data());
      }
      last_ctx = LastContext(v3_, unused, from, current_);
    }
    Context& c = ctx_[current_];
    std::vector<uint8_t>& last = ctx_[last_ctx].last;
    for (size_t i = 0; i < n_; ++i) {
      if (changed_[i]) {
        last[i] = Fold(last[i] +
                       static_cast<int32_t>(dec_[i].DecodeSymbol(c.models[i])));
      }
      item[i] = last[i];
    }
  }

 private:
  struct Context {
    bool unused = true;
    std::vector<SymbolModel> models;
    std::vector<uint8_t> last;
  };
  void InitContext(uint32_t i, const uint8_t* item) {
    Context& c = ctx_[i];
    for (auto& m : c.models) m.Init();
    std::memcpy(c.last.data(), item, n_);
    c.unused = false;
  }

  size_t n_;
  bool v3_;
  std::vector<ArithmeticDecoder> dec_;
  std::vector<bool> changed_;
  std::array<Context, 4> ctx_;
  uint32_t current_ = 0;
};

const char* ItemName(uint16_t type) {
  switch (static_cast<LazItemType>(type)) {
    case LazItemType::kByte:
      return "BYTE";
    case LazItemType::kPoint10:
      return "POINT10";
    case LazItemType::kGpsTime11:
      return "GPSTIME11";
    case LazItemType::kRgb12:
      return "RGB12";
    case LazItemType::kWavePacket13:
      return "WAVEPACKET13";
    case LazItemType::kPoint14:
      return "POINT14";
    case LazItemType::kRgb14:
      return "RGB14";
    case LazItemType::kRgbNir14:
      return "RGBNIR14";
    case LazItemType::kWavePacket14:
      return "WAVEPACKET14";
    case LazItemType::kByte14:
      return "BYTE14";
  }
  return "unknown";
}

}  // namespace

absl::StatusOr<LaszipVlr> ParseLaszipVlr(const std::string& data,
                                         uint64_t vlr_offset, int point_format,
                                         int record_length) {
  const auto* d = reinterpret_cast<const uint8_t*>(data.data());
  auto bad = [&](const std::string& what) {
    return absl::InvalidArgumentError(
        StrCat("bad laszip VLR at byte offset ", vlr_offset, ": ", what));
  };
  if (data.size() < 34) {
    return bad(StrCat("its ", data.size(),
                      " bytes are fewer than the 34 of its fixed part"));
  }
  LaszipVlr v;
  v.compressor = Get<uint16_t>(d);
  v.coder = Get<uint16_t>(d + 2);
  v.version_major = d[4];
  v.version_minor = d[5];
  v.version_revision = Get<uint16_t>(d + 6);
  v.options = Get<uint32_t>(d + 8);
  v.chunk_size = Get<uint32_t>(d + 12);
  const uint16_t num_items = Get<uint16_t>(d + 32);
  if (data.size() != 34 + 6 * static_cast<size_t>(num_items)) {
    return bad(StrCat(num_items, " items need ", 34 + 6 * num_items,
                      " bytes but the VLR has ", data.size()));
  }
  for (uint16_t i = 0; i < num_items; ++i) {
    const uint8_t* p = d + 34 + 6 * i;
    v.items.push_back(
        {Get<uint16_t>(p), Get<uint16_t>(p + 2), Get<uint16_t>(p + 4)});
  }
  if (v.coder != 0) return bad(StrCat("unknown coder ", v.coder));
  if (v.compressor == 0 || v.compressor == 1) {
    return bad(StrCat(
        "compressor ", v.compressor,
        v.compressor == 0 ? " (none)" : " (pointwise, not chunked)",
        " is not supported; vantage reads chunked LAZ (LASzip 2.0 and later; "
        "re-compress with 'laszip -i in.laz -o out.laz')"));
  }
  if (v.compressor > 3) return bad(StrCat("unknown compressor ", v.compressor));
  if (v.chunk_size == 0) return bad("chunk size 0");
  // The items each point format implies, in record order (LASzip
  // laszip.cpp, setup()).
  std::vector<LazItemType> want;
  const bool layered = v.compressor == 3;
  switch (point_format) {
    case 0:
      want = {LazItemType::kPoint10};
      break;
    case 1:
      want = {LazItemType::kPoint10, LazItemType::kGpsTime11};
      break;
    case 2:
      want = {LazItemType::kPoint10, LazItemType::kRgb12};
      break;
    case 3:
      want = {LazItemType::kPoint10, LazItemType::kGpsTime11,
              LazItemType::kRgb12};
      break;
    case 6:
      want = {LazItemType::kPoint14};
      break;
    case 7:
      want = {LazItemType::kPoint14, LazItemType::kRgb14};
      break;
    case 8:
      want = {LazItemType::kPoint14, LazItemType::kRgbNir14};
      break;
    default:
      return bad(StrCat("point format ", point_format, " cannot be LAZ here"));
  }
  if (layered != (point_format >= 6)) {
    return bad(StrCat("compressor ", v.compressor,
                      " does not go with point "
                      "format ",
                      point_format, " (", point_format >= 6 ? "3" : "2",
                      " expected)"));
  }
  const LazItemType extra = layered ? LazItemType::kByte14 : LazItemType::kByte;
  const uint16_t want_version = layered ? 3 : 2;
  int total = 0;
  for (size_t i = 0; i < v.items.size(); ++i) {
    const LazItem& it = v.items[i];
    const auto type = static_cast<LazItemType>(it.type);
    const bool expected = i < want.size() ? type == want[i] : type == extra;
    if (!expected) {
      return bad(StrCat("item ", i, " is ", ItemName(it.type), " (type ",
                        it.type, "), which point format ", point_format,
                        " does not have at that place"));
    }
    // Layered items: v3 and v4 (the same bitstream but for the context
    // switch of the items after POINT14, see LastContext).
    if (it.version != want_version && !(layered && it.version == 4)) {
      return bad(StrCat(
          "item ", i, " ", ItemName(it.type), " is version ", it.version,
          "; supported is version ", want_version, layered ? " or 4" : "",
          it.version < want_version ? " (written by LASzip 1.x; re-compress "
                                      "with a current laszip)"
                                    : ""));
    }
    int expected_size = -1;
    switch (type) {
      case LazItemType::kPoint10:
        expected_size = 20;
        break;
      case LazItemType::kGpsTime11:
        expected_size = 8;
        break;
      case LazItemType::kRgb12:
      case LazItemType::kRgb14:
        expected_size = 6;
        break;
      case LazItemType::kPoint14:
        expected_size = 30;
        break;
      case LazItemType::kRgbNir14:
        expected_size = 8;
        break;
      default:
        break;
    }
    if (expected_size >= 0 ? it.size != expected_size : it.size == 0) {
      return bad(
          StrCat("item ", i, " ", ItemName(it.type), " has size ", it.size));
    }
    total += it.size;
  }
  if (v.items.size() < want.size()) {
    return bad(StrCat("point format ", point_format, " needs ", want.size(),
                      " items, the VLR lists ", v.items.size()));
  }
  if (total != record_length) {
    return bad(StrCat("its items add up to ", total,
                      " bytes per point but the header's point record length "
                      "is ",
                      record_length));
  }
  return v;
}

struct LazPointDecoder::Impl {
  struct Chunk {
    uint64_t start = 0;  // file byte offset
    uint64_t bytes = 0;
    uint64_t points = 0;
  };

  std::ifstream in;
  LaszipVlr vlr;
  size_t record_length = 0;
  bool layered = false;
  std::vector<Chunk> chunks;
  size_t next_chunk = 0;
  size_t chunk = 0;  // index of the chunk being decoded
  uint64_t left_in_chunk = 0;
  bool first_in_chunk = false;
  std::vector<uint8_t> buf;  // the current chunk's bytes
  ArithmeticDecoder dec;     // chunked (non-layered) items share one
  std::vector<std::unique_ptr<ItemDecoder>> items;
  std::vector<size_t> item_offset;
  uint32_t context = 0;
  absl::Status failed;

  absl::Status Fail(const std::string& what) {
    failed = absl::InvalidArgumentError(
        StrCat("LAZ chunk ", chunk, " (byte offset ", chunks[chunk].start, ", ",
               chunks[chunk].bytes, " bytes): ", what));
    return failed;
  }

  absl::Status LoadChunk() {
    if (next_chunk >= chunks.size()) {
      return absl::InvalidArgumentError("LAZ: read past the last chunk");
    }
    chunk = next_chunk++;
    const Chunk& c = chunks[chunk];
    buf.resize(static_cast<size_t>(c.bytes));
    in.clear();
    in.seekg(static_cast<std::streamoff>(c.start));
    in.read(reinterpret_cast<char*>(buf.data()),
            static_cast<std::streamsize>(buf.size()));
    if (static_cast<uint64_t>(in.gcount()) != c.bytes) {
      return Fail("the file ends inside the chunk");
    }
    left_in_chunk = c.points;
    first_in_chunk = true;
    return absl::OkStatus();
  }

  // The chunk's first record is stored raw; then the decoders start.
  absl::Status StartChunk(uint8_t* out) {
    std::memcpy(out, buf.data(), record_length);
    const uint8_t* rest = buf.data() + record_length;
    const size_t rest_size = buf.size() - record_length;
    if (!layered) {
      for (size_t i = 0; i < items.size(); ++i) {
        items[i]->Init(out + item_offset[i], &context);
      }
      dec.Init(rest, rest_size);
      return absl::OkStatus();
    }
    // Layered: point count, then every item's layer sizes, then the layers
    // in the same order (LASzip LASreadPoint::read, chunk_sizes()).
    size_t layers = 0;
    for (const auto& it : items) layers += it->layer_count();
    const size_t head = 4 + 4 * layers;
    if (rest_size < head) {
      return Fail(StrCat("its ", rest_size,
                         " bytes after the first point are too few for the "
                         "layer table of ",
                         head, " bytes"));
    }
    const uint32_t count = Get<uint32_t>(rest);
    if (count != chunks[chunk].points) {
      return Fail(StrCat("it says it holds ", count,
                         " points, the chunk table says ",
                         chunks[chunk].points));
    }
    uint64_t pos = head;
    size_t li = 0;
    std::vector<std::pair<uint64_t, uint32_t>> spans;
    for (const auto& it : items) {
      for (int l = 0; l < it->layer_count(); ++l) {
        const uint32_t size = Get<uint32_t>(rest + 4 + 4 * li++);
        if (size > rest_size - pos) {
          return Fail(StrCat("layer ", li - 1, " of ", size,
                             " bytes runs past the chunk's end"));
        }
        spans.emplace_back(pos, size);
        pos += size;
      }
    }
    li = 0;
    for (size_t i = 0; i < items.size(); ++i) {
      for (int l = 0; l < items[i]->layer_count(); ++l, ++li) {
        items[i]->SetLayer(l, rest + spans[li].first, spans[li].second);
      }
    }
    for (size_t i = 0; i < items.size(); ++i) {
      items[i]->Init(out + item_offset[i], &context);
    }
    return absl::OkStatus();
  }

  size_t MaxUnread() const {
    if (!layered) return dec.unread();
    size_t most = 0;
    for (const auto& it : items) most = std::max(most, it->max_unread());
    return most;
  }

  bool Overrun() const {
    if (!layered) return dec.overrun();
    for (const auto& it : items) {
      if (it->failed()) return true;
    }
    return false;
  }
};

LazPointDecoder::LazPointDecoder() : impl_(new Impl) {}
LazPointDecoder::~LazPointDecoder() = default;

size_t LazPointDecoder::chunk_count() const { return impl_->chunks.size(); }

absl::StatusOr<std::unique_ptr<LazPointDecoder>> LazPointDecoder::Open(
    const std::string& path, const LaszipVlr& vlr, uint64_t offset_to_points,
    uint64_t point_count, int record_length) {
  std::unique_ptr<LazPointDecoder> d(new LazPointDecoder());
  Impl& m = *d->impl_;
  m.vlr = vlr;
  m.record_length = static_cast<size_t>(record_length);
  m.layered = vlr.compressor == 3;
  std::error_code ec;
  const uint64_t file_size = std::filesystem::file_size(path, ec);
  if (ec) return absl::NotFoundError(StrCat("cannot stat ", path));
  m.in.open(path, std::ios::binary);
  if (!m.in) return absl::NotFoundError(StrCat("cannot open ", path));

  // Items, in record order.
  size_t offset = 0;
  for (const LazItem& it : vlr.items) {
    m.item_offset.push_back(offset);
    offset += it.size;
    switch (static_cast<LazItemType>(it.type)) {
      case LazItemType::kPoint10:
        m.items.push_back(std::make_unique<Point10V2>(&m.dec));
        break;
      case LazItemType::kGpsTime11:
        m.items.push_back(std::make_unique<GpsTime11V2>(&m.dec));
        break;
      case LazItemType::kRgb12:
        m.items.push_back(std::make_unique<Rgb12V2>(&m.dec));
        break;
      case LazItemType::kByte:
        m.items.push_back(std::make_unique<ByteV2>(&m.dec, it.size));
        break;
      case LazItemType::kPoint14:
        m.items.push_back(std::make_unique<Point14V3>());
        break;
      case LazItemType::kRgb14:
        m.items.push_back(std::make_unique<Rgb14V3>(false, it.version));
        break;
      case LazItemType::kRgbNir14:
        m.items.push_back(std::make_unique<Rgb14V3>(true, it.version));
        break;
      case LazItemType::kByte14:
        m.items.push_back(std::make_unique<Byte14V3>(it.size, it.version));
        break;
      default:
        return absl::InvalidArgumentError(
            StrCat("LAZ item ", ItemName(it.type), " is not supported"));
    }
  }

  // The chunk table: an int64 at the start of the point data points to it
  // (or is -1 and the pointer is the file's last 8 bytes, when the writer
  // could not seek back).
  const uint64_t chunks_start = offset_to_points + 8;
  if (chunks_start > file_size) {
    return absl::InvalidArgumentError(
        StrCat("LAZ file ends at byte ", file_size,
               " before the 8-byte chunk table pointer at byte offset ",
               offset_to_points));
  }
  auto read_at = [&](uint64_t pos, void* dst, size_t n) {
    m.in.clear();
    m.in.seekg(static_cast<std::streamoff>(pos));
    m.in.read(static_cast<char*>(dst), static_cast<std::streamsize>(n));
    return static_cast<size_t>(m.in.gcount()) == n;
  };
  int64_t table = 0;
  if (!read_at(offset_to_points, &table, 8)) {
    return absl::InvalidArgumentError(
        StrCat("cannot read the LAZ chunk table pointer at byte offset ",
               offset_to_points));
  }
  uint64_t table_pointer_at = offset_to_points;
  if (table == -1) {
    if (file_size < chunks_start + 8 || !read_at(file_size - 8, &table, 8)) {
      return absl::InvalidArgumentError(
          "LAZ chunk table pointer is -1 and the file has no trailing "
          "pointer");
    }
    table_pointer_at = file_size - 8;
  }
  if (table < 0 || static_cast<uint64_t>(table) < chunks_start ||
      static_cast<uint64_t>(table) > file_size - 8 || file_size < 8) {
    return absl::InvalidArgumentError(
        StrCat("LAZ chunk table pointer ", table, " (at byte offset ",
               table_pointer_at, ") lies outside the file's chunk area [",
               chunks_start, ", ", file_size >= 8 ? file_size - 8 : 0,
               "] (truncated or corrupt file)"));
  }
  const uint64_t table_at = static_cast<uint64_t>(table);
  uint32_t head[2];
  if (!read_at(table_at, head, 8)) {
    return absl::InvalidArgumentError(StrCat(
        "cannot read the LAZ chunk table header at byte offset ", table_at));
  }
  if (head[0] != 0) {
    return absl::InvalidArgumentError(StrCat("LAZ chunk table at byte offset ",
                                             table_at, " has unknown version ",
                                             head[0]));
  }
  const uint64_t num_chunks = head[1];
  // Every chunk holds at least its raw first record, so the space between
  // the pointer and the table bounds the count.
  const uint64_t max_chunks = (table_at - chunks_start) / m.record_length;
  if (num_chunks > max_chunks || num_chunks > point_count ||
      (num_chunks == 0 && point_count > 0)) {
    return absl::InvalidArgumentError(
        StrCat("LAZ chunk table at byte offset ", table_at, " lists ",
               num_chunks, " chunks for ", point_count, " points in ",
               table_at - chunks_start, " bytes of chunk data (at most ",
               std::min(max_chunks, point_count), " possible)"));
  }
  const bool variable = vlr.chunk_size == kLazVariableChunkSize;
  if (num_chunks > 0) {
    // Each entry is at most two 32-bit residuals (under 10 bytes); read no
    // more than that, bounded by the file.
    const uint64_t avail = file_size - table_at - 8;
    const uint64_t want = std::min<uint64_t>(avail, 20 * num_chunks + 16);
    std::vector<uint8_t> bytes(static_cast<size_t>(want));
    if (!read_at(table_at + 8, bytes.data(), bytes.size())) {
      return absl::InvalidArgumentError(
          StrCat("cannot read the LAZ chunk table at byte offset ", table_at));
    }
    ArithmeticDecoder dec;
    dec.Init(bytes.data(), bytes.size());
    IntegerDecompressor ic(32, 2);
    ic.Init();
    uint32_t prev_count = 0, prev_bytes = 0;
    uint64_t pos = chunks_start, points = 0;
    for (uint64_t i = 0; i < num_chunks; ++i) {
      Impl::Chunk c;
      if (variable) {
        prev_count = static_cast<uint32_t>(
            ic.Decompress(dec, static_cast<int32_t>(prev_count), 0));
        c.points = prev_count;
      } else {
        c.points = std::min<uint64_t>(vlr.chunk_size, point_count - points);
      }
      prev_bytes = static_cast<uint32_t>(
          ic.Decompress(dec, static_cast<int32_t>(prev_bytes), 1));
      c.bytes = prev_bytes;
      c.start = pos;
      if (dec.overrun()) {
        return absl::InvalidArgumentError(StrCat(
            "LAZ chunk table at byte offset ", table_at,
            " is truncated or corrupt (entry ", i, " of ", num_chunks, ")"));
      }
      if (c.points == 0 || c.points > point_count - points) {
        return absl::InvalidArgumentError(
            StrCat("LAZ chunk table at byte offset ", table_at, ": chunk ", i,
                   " holds ", c.points, " points, but ", point_count - points,
                   " of the header's ", point_count, " remain"));
      }
      if (c.bytes < m.record_length || c.bytes > table_at - pos) {
        return absl::InvalidArgumentError(
            StrCat("LAZ chunk table at byte offset ", table_at, ": chunk ", i,
                   " at byte offset ", pos, " has ", c.bytes,
                   " bytes, which do not fit between its start and the table (",
                   table_at - pos, " bytes) or hold its first point"));
      }
      if (c.points > kLazMaxPointsPerByte * c.bytes) {
        return absl::InvalidArgumentError(StrCat(
            "LAZ chunk ", i, " at byte offset ", pos, " claims ", c.points,
            " points in ", c.bytes, " bytes (more than ", kLazMaxPointsPerByte,
            " per byte: refused as a decompression bomb)"));
      }
      pos += c.bytes;
      points += c.points;
      m.chunks.push_back(c);
    }
    if (points != point_count) {
      return absl::InvalidArgumentError(
          StrCat("LAZ chunk table at byte offset ", table_at, " covers ",
                 points, " points but the header promises ", point_count));
    }
  }
  return d;
}

absl::Status LazPointDecoder::Read(size_t n, uint8_t* out) {
  Impl& m = *impl_;
  if (!m.failed.ok()) return m.failed;
  for (size_t i = 0; i < n; ++i) {
    uint8_t* rec = out + i * m.record_length;
    if (m.left_in_chunk == 0) RETURN_IF_ERROR(m.LoadChunk());
    if (m.first_in_chunk) {
      RETURN_IF_ERROR(m.StartChunk(rec));
      m.first_in_chunk = false;
    } else {
      for (size_t j = 0; j < m.items.size(); ++j) {
        m.items[j]->Read(rec + m.item_offset[j], &m.context);
      }
      if (m.Overrun()) {
        return m.Fail(StrCat("point ",
                             m.chunks[m.chunk].points - m.left_in_chunk,
                             " of the chunk needs more bytes than the chunk "
                             "has (truncated or corrupt data)"));
      }
    }
    --m.left_in_chunk;
    // An arithmetic-coded stream carries no checksum, but a valid one is
    // consumed to its last byte or nearly (the encoder pads exactly what the
    // decoder reads ahead, LASzip ArithmeticEncoder::done): a stream that
    // ends with bytes to spare was not decoded as it was encoded.
    if (m.left_in_chunk == 0 && m.chunks[m.chunk].points > 1 &&
        m.MaxUnread() > kMaxUnreadAtChunkEnd) {
      return m.Fail(StrCat("its last point was decoded with ", m.MaxUnread(),
                           " bytes of a stream left over (corrupt data)"));
    }
  }
  return absl::OkStatus();
}

}  // namespace vantage::io
