#include <algorithm>
#include <vector>

#include "core/io/laz_items.h"

namespace vantage::io::laz {

namespace {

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

}  // namespace

std::unique_ptr<ItemDecoder> MakeLayeredItemDecoder(const LazItem& item) {
  switch (static_cast<LazItemType>(item.type)) {
    case LazItemType::kPoint14:
      return std::make_unique<Point14V3>();
    case LazItemType::kRgb14:
      return std::make_unique<Rgb14V3>(false, item.version);
    case LazItemType::kRgbNir14:
      return std::make_unique<Rgb14V3>(true, item.version);
    case LazItemType::kByte14:
      return std::make_unique<Byte14V3>(item.size, item.version);
    default:
      return nullptr;
  }
}

}  // namespace vantage::io::laz
