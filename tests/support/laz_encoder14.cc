// The layered half of the test-only LAZ encoder (laz_encoder.h): POINT14
// v3 with RGB14 v3, RGBNIR14 v3 and BYTE14 v3 (LAS 1.4 point formats 6-8),
// the mirror of the layered decoders in core/io/laz_decoder.cc. A layer
// whose attribute is the same for every point of the chunk is written empty,
// as LASzip does; GPS times use only the 32-bit-difference and full-value
// codes.

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <optional>
#include <vector>

#include "tests/support/laz_coder.h"

namespace vantage::testing::lazenc {

namespace {

template <typename T>
T Get(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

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

struct P14 {
  int32_t x, y, z;
  uint16_t intensity;
  uint32_t r, n, class_flags, channel, scan_dir, edge, classification,
      user_data;
  int16_t scan_angle;
  uint16_t psid;
  uint64_t gps;
  bool gps_change = false;
  static P14 Unpack(const char* c) {
    const auto* p = reinterpret_cast<const uint8_t*>(c);
    P14 q;
    q.x = Get<int32_t>(c);
    q.y = Get<int32_t>(c + 4);
    q.z = Get<int32_t>(c + 8);
    q.intensity = Get<uint16_t>(c + 12);
    q.r = p[14] & 0x0F;
    q.n = p[14] >> 4;
    q.class_flags = p[15] & 0x0F;
    q.channel = (p[15] >> 4) & 3;
    q.scan_dir = (p[15] >> 6) & 1;
    q.edge = p[15] >> 7;
    q.classification = p[16];
    q.user_data = p[17];
    q.scan_angle = Get<int16_t>(c + 18);
    q.psid = Get<uint16_t>(c + 20);
    q.gps = Get<uint64_t>(c + 22);
    return q;
  }
};

enum Layer { kXY, kZ, kClass, kFlags, kIntensity, kScan, kUser, kPsid, kGps };
constexpr int kPointLayers = 9;

class Gps3 {
 public:
  Gps3() : multi_(515), zero_(5), ic_(32, 9) {}
  void Init(uint64_t t) {
    last_ = next_ = 0;
    diff_.fill(0);
    time_ = {t, 0, 0, 0};
    multi_.Init();
    zero_.Init();
    ic_.Init();
  }
  void Write(Encoder& enc, uint64_t t) {
    const int64_t d = static_cast<int64_t>(t - time_[last_]);
    const bool fits = d >= std::numeric_limits<int32_t>::min() &&
                      d <= std::numeric_limits<int32_t>::max();
    if (diff_[last_] == 0) {
      if (fits) {
        enc.EncodeSymbol(zero_, 0);
        ic_.Compress(enc, 0, static_cast<int32_t>(d), 0);
        diff_[last_] = static_cast<int32_t>(d);
        time_[last_] = t;
      } else {
        enc.EncodeSymbol(zero_, 1);
        Full(enc, t);
      }
    } else if (fits) {
      enc.EncodeSymbol(multi_, 1);
      ic_.Compress(enc, diff_[last_], static_cast<int32_t>(d), 1);
      time_[last_] = t;
    } else {
      enc.EncodeSymbol(multi_, 511);
      Full(enc, t);
    }
  }

 private:
  void Full(Encoder& enc, uint64_t t) {
    next_ = (next_ + 1) & 3;
    ic_.Compress(enc, static_cast<int32_t>(time_[last_] >> 32),
                 static_cast<int32_t>(t >> 32), 8);
    enc.WriteInt(static_cast<uint32_t>(t));
    time_[next_] = t;
    last_ = next_;
    diff_[last_] = 0;
  }
  SymbolModel multi_, zero_;
  IntegerCompressor ic_;
  uint32_t last_ = 0, next_ = 0;
  std::array<uint64_t, 4> time_{};
  std::array<int32_t, 4> diff_{};
};

// Everything one scanner channel keeps, for all items (they switch
// channel together).
struct Context {
  Context()
      : scanner_channel(3),
        gps_same(13),
        ic_dx(32, 2),
        ic_dy(32, 22),
        ic_z(32, 20),
        ic_intensity(16, 4),
        ic_scan(16, 2),
        ic_psid(16, 1),
        nir_used(4) {
    for (auto& m : changed) m = SymbolModel(128);
    nir_diff = {SymbolModel(256), SymbolModel(256)};
  }
  bool unused = true;
  P14 last{};
  std::array<SymbolModel, 8> changed;
  SymbolModel scanner_channel;
  std::array<std::optional<SymbolModel>, 16> n_models, r_models;
  SymbolModel gps_same;
  IntegerCompressor ic_dx, ic_dy, ic_z;
  std::array<std::optional<SymbolModel>, 64> class_models, flag_models,
      user_models;
  IntegerCompressor ic_intensity, ic_scan, ic_psid;
  Gps3 gps;
  std::array<Median5, 12> dx_median, dy_median;
  std::array<int32_t, 8> last_z{};
  std::array<uint16_t, 8> last_intensity{};
  RgbEncoder rgb;
  SymbolModel nir_used;
  std::array<SymbolModel, 2> nir_diff;
  uint16_t last_nir = 0;
  std::vector<SymbolModel> byte_models;
  std::vector<uint8_t> last_bytes;
};

SymbolModel& Lazy(std::optional<SymbolModel>& m, uint32_t symbols) {
  if (!m) m.emplace(symbols);
  return *m;
}

class LayeredEncoder {
 public:
  LayeredEncoder(int format, size_t record_length, int version)
      : v3_(version == 3),
        rgb_(format >= 7),
        nir_(format == 8),
        extra_(record_length - (format == 6   ? 30
                                : format == 7 ? 36
                                              : 38)),
        base_(record_length - extra_) {}

  std::string Chunk(const char* records, size_t n, size_t rl) {
    // Which layers change within the chunk (empty otherwise).
    const size_t layers =
        kPointLayers + (rgb_ ? 1 : 0) + (nir_ ? 1 : 0) + extra_;
    std::vector<bool> used(layers, false);
    used[kXY] = true;
    const P14 first = P14::Unpack(records);
    for (size_t i = 1; i < n; ++i) {
      const char* rec = records + i * rl;
      const P14 p = P14::Unpack(rec);
      used[kZ] = used[kZ] || p.z != first.z;
      used[kClass] = used[kClass] || p.classification != first.classification;
      used[kFlags] = used[kFlags] || p.edge != first.edge ||
                     p.scan_dir != first.scan_dir ||
                     p.class_flags != first.class_flags;
      used[kIntensity] = used[kIntensity] || p.intensity != first.intensity;
      used[kScan] = used[kScan] || p.scan_angle != first.scan_angle;
      used[kUser] = used[kUser] || p.user_data != first.user_data;
      used[kPsid] = used[kPsid] || p.psid != first.psid;
      used[kGps] = used[kGps] || p.gps != first.gps;
      size_t li = kPointLayers;
      if (rgb_) {
        used[li] = used[li] || std::memcmp(rec + 30, records + 30, 6) != 0;
        ++li;
      }
      if (nir_) {
        used[li] = used[li] || std::memcmp(rec + 36, records + 36, 2) != 0;
        ++li;
      }
      for (size_t b = 0; b < extra_; ++b, ++li) {
        used[li] = used[li] || rec[base_ + b] != records[base_ + b];
      }
    }
    used_ = used;
    enc_.assign(layers, Encoder());
    for (auto& c : ctx_) c.unused = true;
    current_ = first.channel;
    InitContext(current_, first, records);
    for (size_t i = 1; i < n; ++i) Write(records + i * rl);

    std::string out(records, rl);
    const uint32_t count = static_cast<uint32_t>(n);
    out.append(reinterpret_cast<const char*>(&count), 4);
    std::vector<std::string> bytes(layers);
    for (size_t l = 0; l < layers; ++l) {
      if (used[l]) bytes[l] = enc_[l].Done();
      const uint32_t size = static_cast<uint32_t>(bytes[l].size());
      out.append(reinterpret_cast<const char*>(&size), 4);
    }
    for (const auto& b : bytes) out += b;
    return out;
  }

 private:
  // `rest` is the record the context starts from (its RGB, NIR and extra
  // bytes).
  void InitContext(uint32_t i, const P14& from, const char* rest) {
    Context& c = ctx_[i];
    for (auto& m : c.changed) m.Init();
    c.scanner_channel.Init();
    for (auto& m : c.n_models) m.reset();
    for (auto& m : c.r_models) m.reset();
    c.gps_same.Init();
    c.ic_dx.Init();
    c.ic_dy.Init();
    for (auto& m : c.dx_median) m.Init();
    for (auto& m : c.dy_median) m.Init();
    c.ic_z.Init();
    c.last_z.fill(from.z);
    for (auto* a : {&c.class_models, &c.flag_models, &c.user_models}) {
      for (auto& m : *a) m.reset();
    }
    c.ic_intensity.Init();
    c.last_intensity.fill(from.intensity);
    c.ic_scan.Init();
    c.ic_psid.Init();
    c.gps.Init(from.gps);
    c.last = from;
    c.last.gps_change = false;
    if (rgb_) c.rgb.Init(rest + 30);
    c.nir_used.Init();
    c.nir_diff[0].Init();
    c.nir_diff[1].Init();
    if (nir_) c.last_nir = Get<uint16_t>(rest + 36);
    c.byte_models.assign(extra_, SymbolModel(256));
    c.last_bytes.assign(rest + base_, rest + base_ + extra_);
    c.unused = false;
  }

  // Switching channel: the new context starts from the old one's state.
  void InitFromContext(uint32_t i, const Context& old) {
    std::vector<char> rest(base_ + extra_, 0);
    if (rgb_) std::memcpy(rest.data() + 30, old.rgb.last(), 6);
    if (nir_) std::memcpy(rest.data() + 36, &old.last_nir, 2);
    if (extra_ > 0)  // memcpy from an empty vector's null data() is UB
      std::memcpy(rest.data() + base_, old.last_bytes.data(), extra_);
    const P14 from = old.last;
    InitContext(i, from, rest.data());
  }

  void Write(const char* rec) {
    const P14 p = P14::Unpack(rec);
    Context* old = &ctx_[current_];
    uint32_t lpr = old->last.r == 1 ? 1 : 0;
    lpr += old->last.r >= old->last.n ? 2 : 0;
    lpr += old->last.gps_change ? 4 : 0;
    const bool switched = p.channel != current_;
    const bool was_unused = ctx_[p.channel].unused;
    if (switched && was_unused) InitFromContext(p.channel, *old);
    Context& c = ctx_[p.channel];
    // The items after POINT14 predict from `lc`'s last values.
    Context& lc = v3_ && switched && !was_unused ? *old : c;
    P14& last = c.last;
    const bool gps_change = p.gps != last.gps;
    uint32_t changed = 0;
    if (switched) changed |= 1 << 6;
    if (p.psid != last.psid) changed |= 1 << 5;
    if (gps_change) changed |= 1 << 4;
    if (p.scan_angle != last.scan_angle) changed |= 1 << 3;
    if (p.n != last.n) changed |= 1 << 2;
    if (p.r == last.r) {
    } else if (p.r == (last.r + 1) % 16) {
      changed |= 1;
    } else if (p.r == (last.r + 15) % 16) {
      changed |= 2;
    } else {
      changed |= 3;
    }
    Encoder& xy = enc_[kXY];
    xy.EncodeSymbol(old->changed[lpr], changed);
    if (switched) {
      xy.EncodeSymbol(old->scanner_channel, (p.channel + 3 - current_) % 4);
      current_ = p.channel;
      last.channel = p.channel;
    }
    if (changed & (1 << 2)) {
      xy.EncodeSymbol(Lazy(c.n_models[last.n], 16), p.n);
      last.n = p.n;
    }
    if ((changed & 3) == 3) {
      if (gps_change) {
        xy.EncodeSymbol(Lazy(c.r_models[last.r], 16), p.r);
      } else {
        xy.EncodeSymbol(c.gps_same, (p.r + 32 - last.r - 2) % 16);
      }
    }
    last.r = p.r;
    const uint32_t n = p.n, r = p.r;
    const uint32_t m = kReturnMap6[n][r];
    const uint32_t l = std::min<uint32_t>(n > r ? n - r : r - n, 7);
    uint32_t cpr = r == 1 ? 1 : 0;
    cpr += r >= n ? 2 : 0;
    const uint32_t mi = (m << 1) | (gps_change ? 1 : 0);
    const int32_t dx = static_cast<int32_t>(static_cast<uint32_t>(p.x) -
                                            static_cast<uint32_t>(last.x));
    c.ic_dx.Compress(xy, c.dx_median[mi].Get(), dx, n == 1);
    c.dx_median[mi].Add(dx);
    last.x = p.x;
    uint32_t k = c.ic_dx.k();
    const int32_t dy = static_cast<int32_t>(static_cast<uint32_t>(p.y) -
                                            static_cast<uint32_t>(last.y));
    c.ic_dy.Compress(xy, c.dy_median[mi].Get(), dy,
                     (n == 1) + (k < 20 ? (k & ~1u) : 20));
    c.dy_median[mi].Add(dy);
    last.y = p.y;
    if (used_[kZ]) {
      k = (c.ic_dx.k() + c.ic_dy.k()) / 2;
      c.ic_z.Compress(enc_[kZ], c.last_z[l], p.z,
                      (n == 1) + (k < 18 ? (k & ~1u) : 18));
      c.last_z[l] = p.z;
      last.z = p.z;
    }
    if (used_[kClass]) {
      const uint32_t ccc = ((last.classification & 0x1F) << 1) + (cpr == 3);
      enc_[kClass].EncodeSymbol(Lazy(c.class_models[ccc], 256),
                                p.classification);
      last.classification = p.classification;
    }
    if (used_[kFlags]) {
      const uint32_t lf =
          (last.edge << 5) | (last.scan_dir << 4) | last.class_flags;
      enc_[kFlags].EncodeSymbol(
          Lazy(c.flag_models[lf], 64),
          (p.edge << 5) | (p.scan_dir << 4) | p.class_flags);
      last.edge = p.edge;
      last.scan_dir = p.scan_dir;
      last.class_flags = p.class_flags;
    }
    if (used_[kIntensity]) {
      const uint32_t ii = (cpr << 1) | (gps_change ? 1 : 0);
      c.ic_intensity.Compress(enc_[kIntensity], c.last_intensity[ii],
                              p.intensity, cpr);
      c.last_intensity[ii] = p.intensity;
      last.intensity = p.intensity;
    }
    if (used_[kScan] && (changed & (1 << 3))) {
      c.ic_scan.Compress(enc_[kScan], last.scan_angle, p.scan_angle,
                         gps_change ? 1 : 0);
      last.scan_angle = p.scan_angle;
    }
    if (used_[kUser]) {
      enc_[kUser].EncodeSymbol(Lazy(c.user_models[last.user_data / 4], 256),
                               p.user_data);
      last.user_data = p.user_data;
    }
    if (used_[kPsid] && (changed & (1 << 5))) {
      c.ic_psid.Compress(enc_[kPsid], last.psid, p.psid);
      last.psid = p.psid;
    }
    if (used_[kGps] && gps_change) {
      c.gps.Write(enc_[kGps], p.gps);
      last.gps = p.gps;
    }
    last.gps_change = gps_change;
    size_t li = kPointLayers;
    if (rgb_) {
      if (used_[li]) c.rgb.Write(enc_[li], rec + 30, lc.rgb.mutable_last());
      ++li;
    }
    if (nir_) {
      if (used_[li]) {
        const uint16_t v = Get<uint16_t>(rec + 36);
        const uint32_t sym = ((v & 0xFF) != (lc.last_nir & 0xFF)) |
                             (((v & 0xFF00) != (lc.last_nir & 0xFF00)) << 1);
        enc_[li].EncodeSymbol(c.nir_used, sym);
        if (sym & 1) {
          enc_[li].EncodeSymbol(c.nir_diff[0],
                                Fold((v & 0xFF) - (lc.last_nir & 0xFF)));
        }
        if (sym & 2) {
          enc_[li].EncodeSymbol(c.nir_diff[1],
                                Fold((v >> 8) - (lc.last_nir >> 8)));
        }
        lc.last_nir = v;
      }
      ++li;
    }
    for (size_t b = 0; b < extra_; ++b, ++li) {
      if (!used_[li]) continue;
      const uint8_t v = static_cast<uint8_t>(rec[base_ + b]);
      enc_[li].EncodeSymbol(c.byte_models[b], Fold(v - lc.last_bytes[b]));
      lc.last_bytes[b] = v;
    }
  }

  bool v3_, rgb_, nir_;
  size_t extra_, base_;
  std::vector<bool> used_;
  std::vector<Encoder> enc_;
  std::array<Context, 4> ctx_;
  uint32_t current_ = 0;
};

}  // namespace

std::string EncodeLayeredChunk(const char* records, size_t n, int format,
                               size_t record_length, int version) {
  LayeredEncoder e(format, record_length, version);
  return e.Chunk(records, n, record_length);
}

}  // namespace vantage::testing::lazenc
