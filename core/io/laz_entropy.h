#pragma once

// The entropy coder of LASzip (the LAZ format): an adaptive arithmetic
// (range) decoder after Said's FastAC, its symbol and bit models, and the
// "integer compressor" that codes a prediction residual as a bit-length class
// k plus k correction bits. Written from the LASzip specification
// (laszip.org, "LASzip: lossless compression of LiDAR data", Isenburg 2013,
// section 3) and checked bit for bit against LASzip-written files in the
// tests; the constants below are those of that bitstream and cannot change.
//
// The decoder reads from a bounded byte span and never past it: reading
// beyond the span yields zero bytes and sets `overrun()`, which the callers
// turn into an InvalidArgument naming the chunk. No input makes any
// operation here loop more than a few times or allocate.
//
// The model classes are shared with the test-only encoder
// (tests/support/laz_encoder.h); the encoder ignores the decoder table.
//
// Not thread safe; one instance per stream.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace vantage::io::laz {

inline constexpr uint32_t kMinLength = 0x01000000u;  // AC__MinLength
inline constexpr uint32_t kMaxLength = 0xFFFFFFFFu;  // AC__MaxLength
inline constexpr int kBitLengthShift = 13;           // BM__LengthShift
inline constexpr uint32_t kBitMaxCount = 1u << kBitLengthShift;
inline constexpr int kSymLengthShift = 15;  // DM__LengthShift
inline constexpr uint32_t kSymMaxCount = 1u << kSymLengthShift;

// Adaptive binary model (ArithmeticBitModel).
struct BitModel {
  BitModel() { Init(); }
  void Init() {
    bit_0_count = 1;
    bit_count = 2;
    bit_0_prob = 1u << (kBitLengthShift - 1);
    update_cycle = bits_until_update = 4;
  }
  void Update() {
    if ((bit_count += update_cycle) > kBitMaxCount) {
      bit_count = (bit_count + 1) >> 1;
      bit_0_count = (bit_0_count + 1) >> 1;
      if (bit_0_count == bit_count) ++bit_count;
    }
    const uint32_t scale = 0x80000000u / bit_count;
    bit_0_prob = (bit_0_count * scale) >> (31 - kBitLengthShift);
    update_cycle = (5 * update_cycle) >> 2;
    if (update_cycle > 64) update_cycle = 64;
    bits_until_update = update_cycle;
  }
  uint32_t bit_0_count, bit_count, bit_0_prob, update_cycle, bits_until_update;
};

// Adaptive multi-symbol model (ArithmeticModel) over `symbols` symbols
// (2..2048). `distribution[k]` is the cumulative frequency of symbols < k in
// units of 2^-15. Models of more than 16 symbols also keep LASzip's decoder
// table: for each of 2^table_bits slices of the interval, the first symbol
// that can start in it, so a decode bisects only within a slice.
class SymbolModel {
 public:
  explicit SymbolModel(uint32_t symbols = 2)
      : symbols_(symbols), distribution_(symbols), count_(symbols) {
    if (symbols_ > 16) {
      uint32_t table_bits = 3;
      while (symbols_ > (1u << (table_bits + 2))) ++table_bits;
      table_size_ = 1u << table_bits;
      table_shift_ = kSymLengthShift - table_bits;
      table_.resize(table_size_ + 2);
    }
    Init();
  }
  void Init() {
    total_count_ = 0;
    update_cycle_ = symbols_;
    for (auto& c : count_) c = 1;
    Update();
    symbols_until_update_ = update_cycle_ = (symbols_ + 6) >> 1;
  }
  void Update() {
    if ((total_count_ += update_cycle_) > kSymMaxCount) {
      total_count_ = 0;
      for (auto& c : count_) total_count_ += (c = (c + 1) >> 1);
    }
    const uint32_t scale = 0x80000000u / total_count_;
    uint32_t sum = 0, s = 0;
    for (uint32_t k = 0; k < symbols_; ++k) {
      distribution_[k] = (scale * sum) >> (31 - kSymLengthShift);
      sum += count_[k];
      if (table_size_ != 0) {
        const uint32_t w = distribution_[k] >> table_shift_;
        while (s < w) table_[++s] = k - 1;
      }
    }
    if (table_size_ != 0) {
      table_[0] = 0;
      while (s <= table_size_) table_[++s] = symbols_ - 1;
    }
    update_cycle_ = (5 * update_cycle_) >> 2;
    const uint32_t max_cycle = (symbols_ + 6) << 3;
    if (update_cycle_ > max_cycle) update_cycle_ = max_cycle;
    symbols_until_update_ = update_cycle_;
  }
  // Records one occurrence of `sym` (both coder sides call this after
  // coding a symbol).
  void Count(uint32_t sym) {
    ++count_[sym];
    if (--symbols_until_update_ == 0) Update();
  }
  uint32_t symbols() const { return symbols_; }
  uint32_t distribution(uint32_t k) const { return distribution_[k]; }
  const uint32_t* distribution_data() const { return distribution_.data(); }
  bool has_table() const { return table_size_ != 0; }
  uint32_t table_size() const { return table_size_; }
  uint32_t table_shift() const { return table_shift_; }
  uint32_t table(uint32_t i) const { return table_[i]; }

 private:
  uint32_t symbols_;
  std::vector<uint32_t> distribution_;
  std::vector<uint32_t> count_;
  uint32_t total_count_ = 0, update_cycle_ = 0, symbols_until_update_ = 0;
  uint32_t table_size_ = 0, table_shift_ = 0;
  std::vector<uint32_t> table_;
};

// Arithmetic decoder over [data, data + size).
class ArithmeticDecoder {
 public:
  // Starts decoding at `data` (reads the first four bytes).
  void Init(const uint8_t* data, size_t size) {
    p_ = data;
    end_ = data + size;
    overrun_ = false;
    length_ = kMaxLength;
    value_ = 0;
    for (int i = 0; i < 4; ++i) value_ = (value_ << 8) | NextByte();
  }
  // True once the decoder wanted a byte past its span (corrupt or truncated
  // input: a valid stream ends with padding that keeps it inside) or an item
  // decoder met a code a valid stream cannot contain (MarkCorrupt).
  bool overrun() const { return overrun_; }
  void MarkCorrupt() { overrun_ = true; }
  // Bytes of the span not read yet.
  size_t unread() const { return static_cast<size_t>(end_ - p_); }

  uint32_t DecodeBit(BitModel& m) {
    const uint32_t x = m.bit_0_prob * (length_ >> kBitLengthShift);
    const uint32_t sym = value_ >= x;
    if (sym == 0) {
      length_ = x;
      ++m.bit_0_count;
    } else {
      value_ -= x;
      length_ -= x;
    }
    if (length_ < kMinLength) Renorm();
    if (--m.bits_until_update == 0) m.Update();
    return sym;
  }

  // LASzip's decodeSymbol. Always returns a symbol of `m`, whatever the
  // input: on a valid stream value < length, so the table index is below
  // the table size; corrupt input is clamped to the table instead of
  // reading past it.
  uint32_t DecodeSymbol(SymbolModel& m) {
    uint32_t sym, x, y = length_;
    const uint32_t* dist = m.distribution_data();
    if (m.has_table()) {
      length_ >>= kSymLengthShift;
      const uint32_t dv = value_ / length_;
      const uint32_t t = std::min(dv >> m.table_shift(), m.table_size());
      sym = m.table(t);
      uint32_t n = m.table(t + 1) + 1;
      while (n > sym + 1) {
        const uint32_t k = (sym + n) >> 1;
        if (dist[k] > dv) {
          n = k;
        } else {
          sym = k;
        }
      }
      x = dist[sym] * length_;
      if (sym != m.symbols() - 1) y = dist[sym + 1] * length_;
    } else {
      x = sym = 0;
      uint32_t n = m.symbols();
      length_ >>= kSymLengthShift;
      uint32_t k = n >> 1;
      do {
        const uint32_t z = length_ * dist[k];
        if (z > value_) {
          n = k;
          y = z;
        } else {
          sym = k;
          x = z;
        }
      } while ((k = (sym + n) >> 1) != sym);
    }
    value_ -= x;
    length_ = y - x;
    if (length_ < kMinLength) Renorm();
    m.Count(sym);
    return sym;
  }

  // `bits` (1..32) raw bits.
  uint32_t ReadBits(uint32_t bits) {
    if (bits > 19) {
      const uint32_t low = ReadShort();
      return (ReadBits(bits - 16) << 16) | low;
    }
    const uint32_t sym = value_ / (length_ >>= bits);
    value_ -= length_ * sym;
    if (length_ < kMinLength) Renorm();
    return sym & ((1u << bits) - 1);
  }
  uint32_t ReadShort() {
    const uint32_t sym = value_ / (length_ >>= 16);
    value_ -= length_ * sym;
    if (length_ < kMinLength) Renorm();
    return sym & 0xFFFFu;
  }
  uint32_t ReadInt() {
    const uint32_t low = ReadShort();
    return (ReadShort() << 16) | low;
  }

 private:
  uint8_t NextByte() {
    if (p_ < end_) return *p_++;
    overrun_ = true;
    return 0;
  }
  void Renorm() {
    // A valid stream never lets the length reach zero; corrupt input can,
    // and the reference loop would then spin forever.
    if (length_ == 0) {
      overrun_ = true;
      length_ = kMinLength;
    }
    do {
      value_ = (value_ << 8) | NextByte();
    } while ((length_ <<= 8) < kMinLength);
  }

  const uint8_t* p_ = nullptr;
  const uint8_t* end_ = nullptr;
  bool overrun_ = false;
  uint32_t value_ = 0, length_ = kMaxLength;
};

// The models of one IntegerCompressor(bits, contexts, bits_high = 8): per
// context a model of the residual's bit length k (0..corr_bits), and per k a
// model of its high bits (LASzip integercompressor.cpp). LASzip
// re-initialises every model at each chunk start; creating them on first
// use instead is the same stream and makes a chunk start cheap (a 32-bit
// compressor has 25 models of 256 symbols, most never used).
class IntegerModels {
 public:
  IntegerModels(uint32_t bits, uint32_t contexts) {
    if (bits > 0 && bits < 32) {
      corr_bits_ = bits;
      corr_range_ = 1u << bits;
      corr_min_ = -static_cast<int32_t>(corr_range_ / 2);
    } else {
      corr_bits_ = 32;
      corr_range_ = 0;
      corr_min_ = INT32_MIN;
    }
    k_models_.resize(contexts);
    corrector_.resize(corr_bits_ + 1);
  }
  void Init() {
    for (auto& m : k_models_) m.reset();
    bit_.Init();
    for (auto& m : corrector_) m.reset();
  }
  SymbolModel& KModel(uint32_t context) {
    auto& m = k_models_[context];
    if (!m) m.emplace(corr_bits_ + 1);
    return *m;
  }
  SymbolModel& Corrector(uint32_t k) {
    auto& m = corrector_[k];
    if (!m) m.emplace(1u << (k <= kBitsHigh ? k : kBitsHigh));
    return *m;
  }

  static constexpr uint32_t kBitsHigh = 8;
  uint32_t corr_bits_, corr_range_;
  int32_t corr_min_;
  std::vector<std::optional<SymbolModel>> k_models_;
  BitModel bit_;
  std::vector<std::optional<SymbolModel>> corrector_;
  uint32_t k_ = 0;  // bit length of the last residual (contexts use it)
};

// Decoding side of the integer compressor.
class IntegerDecompressor {
 public:
  IntegerDecompressor(uint32_t bits = 16, uint32_t contexts = 1)
      : m_(bits, contexts) {}
  void Init() { m_.Init(); }
  uint32_t k() const { return m_.k_; }

  // The value predicted as `pred`, in context `context`; arithmetic wraps
  // modulo 2^bits (2^32 for 32 bits) as the format does.
  int32_t Decompress(ArithmeticDecoder& dec, int32_t pred,
                     uint32_t context = 0) {
    const uint32_t c = ReadCorrector(dec, m_.KModel(context));
    uint32_t real = static_cast<uint32_t>(pred) + c;
    if (m_.corr_range_ != 0) {
      // Same fold as LASzip's signed compare: real < 0 -> += range,
      // real >= range -> -= range.
      if (static_cast<int32_t>(real) < 0) {
        real += m_.corr_range_;
      } else if (real >= m_.corr_range_) {
        real -= m_.corr_range_;
      }
    }
    return static_cast<int32_t>(real);
  }

 private:
  uint32_t ReadCorrector(ArithmeticDecoder& dec, SymbolModel& k_model) {
    const uint32_t k = dec.DecodeSymbol(k_model);
    m_.k_ = k;
    if (k == 0) return dec.DecodeBit(m_.bit_);
    uint32_t c;
    if (k <= IntegerModels::kBitsHigh) {
      c = dec.DecodeSymbol(m_.Corrector(k));
    } else {
      const uint32_t k1 = k - IntegerModels::kBitsHigh;
      c = dec.DecodeSymbol(m_.Corrector(k));
      c = (c << k1) | dec.ReadBits(k1);
    }
    // Back from [0, 2^k) to [-(2^k - 1), -2^(k-1)] U [2^(k-1) + 1, 2^k];
    // unsigned so that k = 32 (only corrupt input) wraps instead of UB.
    const uint64_t half = uint64_t{1} << (k - 1);
    if (c >= half) return c + 1;
    return static_cast<uint32_t>(c - ((uint64_t{1} << k) - 1));
  }

  IntegerModels m_;
};

}  // namespace vantage::io::laz
