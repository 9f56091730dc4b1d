#include "tests/support/laz_encoder.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <optional>

#include "core/common/strings.h"
#include "tests/support/laz_coder.h"

namespace vantage::testing {

namespace {

using lazenc::Clamp255;
using lazenc::Encoder;
using lazenc::Fold;
using lazenc::IntegerCompressor;
using lazenc::Median5;
using lazenc::RgbEncoder;
using lazenc::SymbolModel;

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

constexpr uint8_t kReturnMap[8][8] = {
    {15, 14, 13, 12, 11, 10, 9, 8},  {14, 0, 1, 3, 6, 10, 10, 9},
    {13, 1, 2, 4, 7, 11, 11, 10},    {12, 3, 4, 5, 8, 12, 12, 11},
    {11, 6, 7, 8, 9, 13, 13, 12},    {10, 10, 11, 12, 13, 14, 14, 13},
    {9, 10, 11, 12, 13, 14, 15, 14}, {8, 9, 10, 11, 12, 13, 14, 15}};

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
    const uint32_t changed =
        ((last_[14] != p[14]) << 5) | ((last_intensity_[m] != intensity) << 4) |
        ((last_[15] != p[15]) << 3) | ((last_[16] != p[16]) << 2) |
        ((last_[17] != p[17]) << 1) |
        (Get<uint16_t>(reinterpret_cast<char*>(last_) + 18) !=
         Get<uint16_t>(item + 18));
    enc.EncodeSymbol(changed_, changed);
    if (changed & 32) enc.EncodeSymbol(Model(bit_byte_[last_[14]]), p[14]);
    if (changed & 16) {
      ic_intensity_.Compress(enc, last_intensity_[m], intensity, m < 3 ? m : 3);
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
    const int32_t dx =
        static_cast<int32_t>(static_cast<uint32_t>(Get<int32_t>(item)) -
                             static_cast<uint32_t>(Get<int32_t>(lc)));
    ic_dx_.Compress(enc, dx_median_[m].Get(), dx, n == 1);
    dx_median_[m].Add(dx);
    uint32_t k = ic_dx_.k();
    const int32_t dy =
        static_cast<int32_t>(static_cast<uint32_t>(Get<int32_t>(item + 4)) -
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
  if (format > 3 && (format < 6 || format > 8)) {
    return absl::InvalidArgumentError("formats 0-3 and 6-8 only");
  }
  const bool layered = format >= 6;
  if (offset + count * rl > las.size()) {
    return absl::InvalidArgumentError("truncated LAS");
  }
  const bool gps = format == 1 || format == 3;
  const bool rgb = format == 2 || format == 3;
  const int base = layered ? (format == 6   ? 30
                              : format == 7 ? 36
                                            : 38)
                           : 20 + (gps ? 8 : 0) + (rgb ? 6 : 0);
  if (rl < base) return absl::InvalidArgumentError("record too short");

  // The laszip VLR.
  std::string vlr;
  const bool variable = !options.variable_chunk_counts.empty();
  Append<uint16_t>(&vlr, layered ? 3 : 2);  // layered / pointwise chunked
  Append<uint16_t>(&vlr, 0);                // coder: arithmetic
  vlr += layered ? std::string{3, 4} : std::string{2, 2};  // LASzip 3.4/2.2
  Append<uint16_t>(&vlr, 0);
  Append<uint32_t>(&vlr, 0);
  Append<uint32_t>(&vlr, variable ? 0xFFFFFFFFu : options.chunk_size);
  Append<int64_t>(&vlr, -1);
  Append<int64_t>(&vlr, -1);
  std::vector<std::array<uint16_t, 3>> items;
  if (layered) {
    const uint16_t v = static_cast<uint16_t>(options.layered_version);
    items.push_back({10, 30, v});
    if (format == 7) items.push_back({11, 6, v});
    if (format == 8) items.push_back({12, 8, v});
    if (rl > base) items.push_back({14, static_cast<uint16_t>(rl - base), v});
  } else {
    items.push_back({6, 20, 2});
    if (gps) items.push_back({7, 8, 2});
    if (rgb) items.push_back({8, 6, 2});
    if (rl > base) items.push_back({0, static_cast<uint16_t>(rl - base), 2});
  }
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
      const uint32_t c =
          static_cast<uint32_t>(std::min<uint64_t>(left, options.chunk_size));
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
    const char* first = las.data() + offset + done * rl;
    const std::string chunk =
        (layered ? lazenc::EncodeLayeredChunk(first, c, format, rl,
                                              options.layered_version)
                 : EncodeChunk(first, c, format, rl)) +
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
    if (las[25] >= 4 && header_size >= 375) {
      Put<uint64_t>(&out, 247, total);
    } else {
      Put<uint32_t>(&out, 107, static_cast<uint32_t>(total));
    }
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
  const bool v14 = format >= 6;
  const uint16_t header_size = v14 ? 375 : 227;
  std::string h(header_size, '\0');
  std::memcpy(h.data(), "LASF", 4);
  h[24] = 1;
  h[25] = v14 ? 4 : 2;
  Put<uint16_t>(&h, 94, header_size);
  Put<uint32_t>(&h, 96, header_size);
  Put<uint32_t>(&h, 100, 0);
  h[104] = static_cast<char>(format);
  Put<uint16_t>(&h, 105, static_cast<uint16_t>(record_length));
  if (v14) {
    Put<uint64_t>(&h, 247, n);  // the legacy count stays 0 for formats 6+
  } else {
    Put<uint32_t>(&h, 107, static_cast<uint32_t>(n));
  }
  std::array<int32_t, 3> lo{INT32_MAX, INT32_MAX, INT32_MAX},
      hi{INT32_MIN, INT32_MIN, INT32_MIN};
  for (size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      const int32_t v =
          Get<int32_t>(records.data() + i * record_length + 4 * a);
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
