#include "core/io/laz_items.h"

namespace vantage::io::laz {

namespace {

// Context tables of the POINT10 v2 item (laszip_common_v2.hpp): a context
// per (number of returns n, return number r), with "impossible" pairs mapped
// to further contexts because real files have them.
constexpr uint8_t kReturnMap[8][8] = {
    {15, 14, 13, 12, 11, 10, 9, 8},  {14, 0, 1, 3, 6, 10, 10, 9},
    {13, 1, 2, 4, 7, 11, 11, 10},    {12, 3, 4, 5, 8, 12, 12, 11},
    {11, 6, 7, 8, 9, 13, 13, 12},    {10, 10, 11, 12, 13, 14, 14, 13},
    {9, 10, 11, 12, 13, 14, 15, 14}, {8, 9, 10, 11, 12, 13, 14, 15}};
}  // namespace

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

namespace {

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

}  // namespace

std::unique_ptr<ItemDecoder> MakeChunkedItemDecoder(const LazItem& item,
                                                    ArithmeticDecoder* dec) {
  switch (static_cast<LazItemType>(item.type)) {
    case LazItemType::kPoint10:
      return std::make_unique<Point10V2>(dec);
    case LazItemType::kGpsTime11:
      return std::make_unique<GpsTime11V2>(dec);
    case LazItemType::kRgb12:
      return std::make_unique<Rgb12V2>(dec);
    case LazItemType::kByte:
      return std::make_unique<ByteV2>(dec, item.size);
    default:
      return nullptr;
  }
}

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

}  // namespace vantage::io::laz
