#include "tests/support/laz_encoder.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <optional>

#include "core/common/strings.h"
#include "core/io/laz_entropy.h"

namespace vantage::testing {

namespace {

using io::laz::BitModel;
using io::laz::IntegerModels;
using io::laz::kBitLengthShift;
using io::laz::kMaxLength;
using io::laz::kMinLength;
using io::laz::kSymLengthShift;
using io::laz::SymbolModel;

template <typename T>
T Get(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}
template <typename T>
void Put(std::string* s, size_t at, T v) {
  std::memcpy(s->data() + at, &v, sizeof(T));
}
template <typename T>
void Append(std::string* s, T v) {
  s->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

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
    uint64_t c1 = c <= 0 ? static_cast<uint64_t>(-c)
                         : static_cast<uint64_t>(c - 1);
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
    const uint32_t v = static_cast<uint32_t>(
        c < 0 ? c + ((int64_t{1} << k) - 1) : c - 1);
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

constexpr uint8_t kReturnMap[8][8] = {
    {15, 14, 13, 12, 11, 10, 9, 8},  {14, 0, 1, 3, 6, 10, 10, 9},
    {13, 1, 2, 4, 7, 11, 11, 10},    {12, 3, 4, 5, 8, 12, 12, 11},
    {11, 6, 7, 8, 9, 13, 13, 12},    {10, 10, 11, 12, 13, 14, 14, 13},
    {9, 10, 11, 12, 13, 14, 15, 14}, {8, 9, 10, 11, 12, 13, 14, 15}};

uint8_t Fold(int32_t v) { return static_cast<uint8_t>(v); }
int32_t Clamp255(int32_t v) { return v < 0 ? 0 : (v > 255 ? 255 : v); }

class Point10Encoder {
 public:
  Point10Encoder()
      : changed_(64),
        ic_intensity_(16, 4),
        ic_point_source_(16, 1),
        ic_dx_(32, 2),
        ic_dy_(32, 22),
        ic_z_(32, 20) {}
  void Init(const char* item) {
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
    for (auto* a : {&bit_byte_, &classification_, &user_data_}) {
      for (auto& m : *a) m.reset();
    }
    ic_dx_.Init();
    ic_dy_.Init();
    ic_z_.Init();
    std::memcpy(last_, item, 20);
    last_[12] = last_[13] = 0;
  }
  void Write(Encoder& enc, const char* item) {
    const auto* p = reinterpret_cast<const uint8_t*>(item);
    const uint32_t r = p[14] & 7, n = (p[14] >> 3) & 7;
    const uint32_t m = kReturnMap[n][r];
    const uint32_t l = n > r ? n - r : r - n;
    const uint16_t intensity = Get<uint16_t>(item + 12);
    const uint32_t changed = ((last_[14] != p[14]) << 5) |
                             ((last_intensity_[m] != intensity) << 4) |
                             ((last_[15] != p[15]) << 3) |
                             ((last_[16] != p[16]) << 2) |
                             ((last_[17] != p[17]) << 1) |
                             (Get<uint16_t>(reinterpret_cast<char*>(last_) +
                                            18) != Get<uint16_t>(item + 18));
    enc.EncodeSymbol(changed_, changed);
    if (changed & 32) enc.EncodeSymbol(Model(bit_byte_[last_[14]]), p[14]);
    if (changed & 16) {
      ic_intensity_.Compress(enc, last_intensity_[m], intensity,
                             m < 3 ? m : 3);
      last_intensity_[m] = intensity;
    }
    if (changed & 8) {
      enc.EncodeSymbol(Model(classification_[last_[15]]), p[15]);
    }
    if (changed & 4) {
      enc.EncodeSymbol(scan_angle_[(p[14] >> 6) & 1], Fold(p[16] - last_[16]));
    }
    if (changed & 2) enc.EncodeSymbol(Model(user_data_[last_[17]]), p[17]);
    if (changed & 1) {
      ic_point_source_.Compress(
          enc, Get<uint16_t>(reinterpret_cast<char*>(last_) + 18),
          Get<uint16_t>(item + 18));
    }
    const auto lc = reinterpret_cast<const char*>(last_);
    const int32_t dx = static_cast<int32_t>(
        static_cast<uint32_t>(Get<int32_t>(item)) -
        static_cast<uint32_t>(Get<int32_t>(lc)));
    ic_dx_.Compress(enc, dx_median_[m].Get(), dx, n == 1);
    dx_median_[m].Add(dx);
    uint32_t k = ic_dx_.k();
    const int32_t dy = static_cast<int32_t>(
        static_cast<uint32_t>(Get<int32_t>(item + 4)) -
        static_cast<uint32_t>(Get<int32_t>(lc + 4)));
    ic_dy_.Compress(enc, dy_median_[m].Get(), dy,
                    (n == 1) + (k < 20 ? (k & ~1u) : 20));
    dy_median_[m].Add(dy);
    k = (ic_dx_.k() + ic_dy_.k()) / 2;
    const int32_t z = Get<int32_t>(item + 8);
    ic_z_.Compress(enc, last_height_[l], z,
                   (n == 1) + (k < 18 ? (k & ~1u) : 18));
    last_height_[l] = z;
    std::memcpy(last_, item, 20);
  }

 private:
  static SymbolModel& Model(std::optional<SymbolModel>& m) {
    if (!m) m.emplace(256);
    return *m;
  }
  SymbolModel changed_;
  IntegerCompressor ic_intensity_;
  std::array<SymbolModel, 2> scan_angle_{SymbolModel(256), SymbolModel(256)};
  IntegerCompressor ic_point_source_;
  std::array<std::optional<SymbolModel>, 256> bit_byte_, classification_,
      user_data_;
  IntegerCompressor ic_dx_, ic_dy_, ic_z_;
  std::array<Median5, 16> dx_median_, dy_median_;
  std::array<uint16_t, 16> last_intensity_{};
  std::array<int32_t, 8> last_height_{};
  uint8_t last_[20] = {};
};

// GPSTIME11 v2, using only the "32-bit difference" and "full value" codes
// (and "unchanged"), tracking the state the decoder keeps.
class GpsEncoder {
 public:
  GpsEncoder() : multi_(516), zero_diff_(6), ic_(32, 9) {}
  void Init(const char* item) {
    last_ = next_ = 0;
    diff_.fill(0);
    time_ = {Get<uint64_t>(item), 0, 0, 0};
    multi_.Init();
    zero_diff_.Init();
    ic_.Init();
  }
  void Write(Encoder& enc, const char* item) {
    const uint64_t t = Get<uint64_t>(item);
    const int64_t d = static_cast<int64_t>(t - time_[last_]);
    const bool fits = d >= std::numeric_limits<int32_t>::min() &&
                      d <= std::numeric_limits<int32_t>::max();
    if (diff_[last_] == 0) {
      if (d == 0) {
        enc.EncodeSymbol(zero_diff_, 0);
      } else if (fits) {
        enc.EncodeSymbol(zero_diff_, 1);
        ic_.Compress(enc, 0, static_cast<int32_t>(d), 0);
        diff_[last_] = static_cast<int32_t>(d);
        time_[last_] = t;
      } else {
        enc.EncodeSymbol(zero_diff_, 2);
        Full(enc, t);
      }
      return;
    }
    if (d == 0) {
      enc.EncodeSymbol(multi_, 511);
    } else if (fits) {
      enc.EncodeSymbol(multi_, 1);
      ic_.Compress(enc, diff_[last_], static_cast<int32_t>(d), 1);
      time_[last_] = t;
    } else {
      enc.EncodeSymbol(multi_, 512);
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
  SymbolModel multi_, zero_diff_;
  IntegerCompressor ic_;
  uint32_t last_ = 0, next_ = 0;
  std::array<uint64_t, 4> time_{};
  std::array<int32_t, 4> diff_{};
};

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
  void Write(Encoder& enc, const char* item) {
    uint16_t c[3];
    std::memcpy(c, item, 6);
    const uint16_t* l = last_;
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
        enc.EncodeSymbol(diff_[2], Fold((c[1] & 0xFF) -
                                        Clamp255(diff_l + (l[1] & 0xFF))));
      }
      if (sym & 16) {
        diff_l = (diff_l + (c[1] & 0xFF) - (l[1] & 0xFF)) / 2;
        enc.EncodeSymbol(diff_[4], Fold((c[2] & 0xFF) -
                                        Clamp255(diff_l + (l[2] & 0xFF))));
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
    std::memcpy(last_, c, 6);
  }

 private:
  SymbolModel used_;
  std::array<SymbolModel, 6> diff_;
  uint16_t last_[3] = {};
};

class ByteEncoder {
 public:
  explicit ByteEncoder(size_t n) : models_(n, SymbolModel(256)), last_(n) {}
  void Init(const char* item) {
    for (auto& m : models_) m.Init();
    std::memcpy(last_.data(), item, last_.size());
  }
  void Write(Encoder& enc, const char* item) {
    for (size_t i = 0; i < last_.size(); ++i) {
      enc.EncodeSymbol(models_[i],
                       Fold(static_cast<uint8_t>(item[i]) - last_[i]));
      last_[i] = static_cast<uint8_t>(item[i]);
    }
  }

 private:
  std::vector<SymbolModel> models_;
  std::vector<uint8_t> last_;
};

std::string EncodeChunk(const char* records, size_t n, int format,
                        size_t record_length) {
  const bool gps = format == 1 || format == 3;
  const bool rgb = format == 2 || format == 3;
  const size_t base = 20 + (gps ? 8 : 0) + (rgb ? 6 : 0);
  Point10Encoder p10;
  GpsEncoder g;
  RgbEncoder c;
  ByteEncoder extra(record_length - base);
  std::string out(records, record_length);
  p10.Init(records);
  if (gps) g.Init(records + 20);
  if (rgb) c.Init(records + 20 + (gps ? 8 : 0));
  if (record_length > base) extra.Init(records + base);
  Encoder enc;
  for (size_t i = 1; i < n; ++i) {
    const char* r = records + i * record_length;
    p10.Write(enc, r);
    if (gps) g.Write(enc, r + 20);
    if (rgb) c.Write(enc, r + 20 + (gps ? 8 : 0));
    if (record_length > base) extra.Write(enc, r + base);
  }
  return out + enc.Done();
}

}  // namespace

absl::StatusOr<std::string> EncodeLaz(const std::string& las,
                                      const LazWriteOptions& options) {
  if (las.size() < 227 || las.compare(0, 4, "LASF") != 0) {
    return absl::InvalidArgumentError("not a LAS file");
  }
  const uint16_t header_size = Get<uint16_t>(las.data() + 94);
  const uint32_t offset = Get<uint32_t>(las.data() + 96);
  const uint32_t num_vlrs = Get<uint32_t>(las.data() + 100);
  const int format = static_cast<uint8_t>(las[104]);
  const uint16_t rl = Get<uint16_t>(las.data() + 105);
  uint64_t count = Get<uint32_t>(las.data() + 107);
  if (las[25] >= 4 && header_size >= 375) {
    const uint64_t c64 = Get<uint64_t>(las.data() + 247);
    if (c64) count = c64;
  }
  if (format > 3) return absl::InvalidArgumentError("formats 0-3 only");
  if (offset + count * rl > las.size()) {
    return absl::InvalidArgumentError("truncated LAS");
  }
  const bool gps = format == 1 || format == 3;
  const bool rgb = format == 2 || format == 3;
  const int base = 20 + (gps ? 8 : 0) + (rgb ? 6 : 0);

  // The laszip VLR.
  std::string vlr;
  const bool variable = !options.variable_chunk_counts.empty();
  Append<uint16_t>(&vlr, 2);  // compressor: pointwise chunked
  Append<uint16_t>(&vlr, 0);  // coder: arithmetic
  vlr += std::string{2, 2};   // LASzip 2.2
  Append<uint16_t>(&vlr, 0);
  Append<uint32_t>(&vlr, 0);
  Append<uint32_t>(&vlr, variable ? 0xFFFFFFFFu : options.chunk_size);
  Append<int64_t>(&vlr, -1);
  Append<int64_t>(&vlr, -1);
  std::vector<std::array<uint16_t, 3>> items = {{6, 20, 2}};
  if (gps) items.push_back({7, 8, 2});
  if (rgb) items.push_back({8, 6, 2});
  if (rl > base) items.push_back({0, static_cast<uint16_t>(rl - base), 2});
  Append<uint16_t>(&vlr, static_cast<uint16_t>(items.size()));
  for (const auto& it : items) {
    for (const uint16_t v : it) Append<uint16_t>(&vlr, v);
  }
  std::string vlr_header(54, '\0');
  std::memcpy(vlr_header.data() + 2, "laszip encoded", 14);
  Put<uint16_t>(&vlr_header, 18, 22204);
  Put<uint16_t>(&vlr_header, 20, static_cast<uint16_t>(vlr.size()));

  std::string out = las.substr(0, offset);
  out[104] = static_cast<char>(format | 0x80);
  Put<uint32_t>(&out, 100, num_vlrs + 1);
  const uint32_t new_offset =
      offset + static_cast<uint32_t>(vlr_header.size() + vlr.size());
  Put<uint32_t>(&out, 96, new_offset);
  if (las[25] >= 4 && header_size >= 375) {
    Put<uint64_t>(&out, 235, 0);  // no EVLRs
    Put<uint32_t>(&out, 243, 0);
  }
  out += vlr_header + vlr;

  // Chunks.
  std::vector<uint32_t> counts = options.variable_chunk_counts;
  if (!variable) {
    for (uint64_t left = count; left > 0;) {
      const uint32_t c = static_cast<uint32_t>(
          std::min<uint64_t>(left, options.chunk_size));
      counts.push_back(c);
      left -= c;
    }
  }
  const size_t pointer_at = out.size();
  Append<int64_t>(&out, 0);
  std::vector<uint32_t> sizes;
  uint64_t done = 0;
  for (const uint32_t c : counts) {
    if (done + c > count) {
      return absl::InvalidArgumentError("chunk counts exceed the points");
    }
    const std::string chunk =
        EncodeChunk(las.data() + offset + done * rl, c, format, rl) +
        std::string(options.chunk_padding, '\xA5');
    sizes.push_back(static_cast<uint32_t>(chunk.size()));
    out += chunk;
    done += c;
  }
  const int64_t table_at = static_cast<int64_t>(out.size());
  Put<int64_t>(&out, pointer_at, options.table_pointer_at_end ? -1 : table_at);
  Append<uint32_t>(&out, 0);
  Append<uint32_t>(&out, static_cast<uint32_t>(counts.size()));
  Encoder enc;
  IntegerCompressor ic(32, 2);
  ic.Init();
  uint32_t prev_count = 0, prev_size = 0;
  std::vector<uint32_t> claimed = counts;
  if (!options.table_counts_override.empty()) {
    claimed = options.table_counts_override;
    claimed.resize(counts.size());
    uint64_t total = 0;
    for (const uint32_t c : claimed) total += c;
    Put<uint32_t>(&out, 107, static_cast<uint32_t>(total));
  }
  for (size_t i = 0; i < counts.size(); ++i) {
    if (variable) {
      ic.Compress(enc, static_cast<int32_t>(prev_count),
                  static_cast<int32_t>(claimed[i]), 0);
      prev_count = claimed[i];
    }
    const uint32_t size = sizes[i] + options.table_bytes_delta;
    ic.Compress(enc, static_cast<int32_t>(prev_size),
                static_cast<int32_t>(size), 1);
    prev_size = size;
  }
  out += enc.Done();
  if (options.table_pointer_at_end) Append<int64_t>(&out, table_at);
  return out;
}

std::string MakeLas(int format, int record_length,
                    const std::vector<char>& records) {
  const size_t n = records.size() / record_length;
  std::string h(227, '\0');
  std::memcpy(h.data(), "LASF", 4);
  h[24] = 1;
  h[25] = 2;
  Put<uint16_t>(&h, 94, 227);
  Put<uint32_t>(&h, 96, 227);
  Put<uint32_t>(&h, 100, 0);
  h[104] = static_cast<char>(format);
  Put<uint16_t>(&h, 105, static_cast<uint16_t>(record_length));
  Put<uint32_t>(&h, 107, static_cast<uint32_t>(n));
  std::array<int32_t, 3> lo{INT32_MAX, INT32_MAX, INT32_MAX},
      hi{INT32_MIN, INT32_MIN, INT32_MIN};
  for (size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      const int32_t v = Get<int32_t>(records.data() + i * record_length + 4 * a);
      lo[a] = std::min(lo[a], v);
      hi[a] = std::max(hi[a], v);
    }
  }
  for (int a = 0; a < 3; ++a) {
    Put<double>(&h, 131 + 8 * a, 0.01);
    Put<double>(&h, 155 + 8 * a, 0.0);
    Put<double>(&h, 179 + 16 * a, n ? hi[a] * 0.01 : 0.0);
    Put<double>(&h, 187 + 16 * a, n ? lo[a] * 0.01 : 0.0);
  }
  return h + std::string(records.begin(), records.end());
}

}  // namespace vantage::testing
