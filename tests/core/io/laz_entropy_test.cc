#include "core/io/laz_entropy.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <random>

#include "core/io/laz_decoder.h"
#include "tests/support/laz_coder.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::io::laz {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::SharedData;
using ::vantage::testing::StatusIs;
using ::vantage::testing::lazenc::Encoder;
using ::vantage::testing::lazenc::IntegerCompressor;

TEST(SymbolModel, StartsUniformAndAdaptsTowardsFrequentSymbols) {
  SymbolModel m(8);
  for (uint32_t k = 0; k < 8; ++k) EXPECT_EQ(m.distribution(k), k * 4096);
  for (int i = 0; i < 2000; ++i) m.Count(3);
  // Symbol 3's share of [0, 2^15) is now far above 1/8.
  EXPECT_GT(m.distribution(4) - m.distribution(3), 20000u);
  m.Init();
  EXPECT_EQ(m.distribution(4) - m.distribution(3), 4096u);
}

TEST(SymbolModel, DecoderTableBracketsEverySlice) {
  // For each slice of [0, 2^15) the table gives a symbol at or below the
  // one its first value falls in, and (next entry) one at or above the one
  // its last value falls in: the decoder bisects only between them.
  SymbolModel m(300);
  std::mt19937 rng(1);
  for (int i = 0; i < 5000; ++i) m.Count(rng() % 17 == 0 ? rng() % 300 : 42);
  ASSERT_TRUE(m.has_table());
  auto symbol_at = [&](uint32_t v) {
    uint32_t s = 0;
    while (s + 1 < 300 && m.distribution(s + 1) <= v) ++s;
    return s;
  };
  for (uint32_t t = 0; t < m.table_size(); ++t) {
    const uint32_t lo = t << m.table_shift();
    const uint32_t hi = lo + (1u << m.table_shift()) - 1;
    EXPECT_LE(m.table(t), symbol_at(lo)) << "slice " << t;
    EXPECT_GE(m.table(t + 1) + 1, symbol_at(hi) + 1) << "slice " << t;
  }
}

// Random symbols, bits and integers through the test encoder and back.
TEST(ArithmeticDecoder, DecodesWhatTheEncoderWrote) {
  std::mt19937 rng(7);
  struct Op {
    int kind;
    uint32_t v;
  };
  std::vector<Op> ops;
  for (int i = 0; i < 20000; ++i) {
    const int kind = static_cast<int>(rng() % 5);
    uint32_t v = rng();
    if (kind == 0) v = rng() % 3 == 0 ? v % 256 : 7;  // skewed symbols
    if (kind == 1) v &= 1;
    if (kind == 2) v &= (1u << 13) - 1;  // 13 raw bits
    ops.push_back({kind, v});
  }
  SymbolModel es(256), ds(256);
  BitModel eb, db;
  IntegerCompressor ic(32, 3);
  IntegerDecompressor id(32, 3);
  ic.Init();
  id.Init();
  Encoder enc;
  int32_t pred = 0;
  for (const Op& op : ops) {
    switch (op.kind) {
      case 0:
        enc.EncodeSymbol(es, op.v);
        break;
      case 1:
        enc.EncodeBit(eb, op.v);
        break;
      case 2:
        enc.WriteBits(13, op.v);
        break;
      case 3:
        enc.WriteInt(op.v);
        break;
      default:
        ic.Compress(enc, pred, static_cast<int32_t>(op.v), op.v % 3);
        pred = static_cast<int32_t>(op.v / 2);
    }
  }
  const std::string bytes = enc.Done();
  ArithmeticDecoder dec;
  dec.Init(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  pred = 0;
  for (size_t i = 0; i < ops.size(); ++i) {
    const Op& op = ops[i];
    uint32_t got = 0;
    switch (op.kind) {
      case 0:
        got = dec.DecodeSymbol(ds);
        break;
      case 1:
        got = dec.DecodeBit(db);
        break;
      case 2:
        got = dec.ReadBits(13);
        break;
      case 3:
        got = dec.ReadInt();
        break;
      default:
        got = static_cast<uint32_t>(id.Decompress(dec, pred, op.v % 3));
        pred = static_cast<int32_t>(op.v / 2);
    }
    ASSERT_EQ(got, op.v) << "op " << i << " kind " << op.kind;
  }
  EXPECT_FALSE(dec.overrun());
  EXPECT_EQ(dec.unread(), 0u);  // consumed to the last byte
}

TEST(IntegerDecompressor, WrapsModuloItsBitWidth) {
  // A 16-bit compressor codes 65535 -> 2 as a +3 step, not -65533.
  IntegerCompressor ic(16, 1);
  IntegerDecompressor id(16, 1);
  ic.Init();
  id.Init();
  Encoder enc;
  ic.Compress(enc, 65535, 2);
  EXPECT_EQ(ic.k(), 2u);  // |3| needs 2 bits
  ic.Compress(enc, 0, 40000);
  const std::string bytes = enc.Done();
  ArithmeticDecoder dec;
  dec.Init(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  EXPECT_EQ(id.Decompress(dec, 65535), 2);
  EXPECT_EQ(id.k(), 2u);
  EXPECT_EQ(id.Decompress(dec, 0), 40000);
}

TEST(ArithmeticDecoder, GarbageNeverLeavesTheModelsRangeNorTheBuffer) {
  // Random bytes are not a stream: every decode must still return a symbol
  // of its model, finish promptly, and flag the read past the end.
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> junk(1 + rng() % 64);
    for (auto& b : junk) b = static_cast<uint8_t>(rng());
    if (trial % 10 == 0) std::fill(junk.begin(), junk.end(), 0xFF);
    ArithmeticDecoder dec;
    dec.Init(junk.data(), junk.size());
    SymbolModel m(516), small(5);
    BitModel bit;
    IntegerDecompressor id(32, 2);
    id.Init();
    for (int i = 0; i < 2000; ++i) {
      ASSERT_LT(dec.DecodeSymbol(m), 516u);
      ASSERT_LT(dec.DecodeSymbol(small), 5u);
      ASSERT_LE(dec.DecodeBit(bit), 1u);
      ASSERT_LT(dec.ReadBits(7), 128u);
      id.Decompress(dec, static_cast<int32_t>(rng()), i % 2);
      ASSERT_LE(id.k(), 32u);
    }
    EXPECT_TRUE(dec.overrun()) << "trial " << trial;
  }
}

TEST(ParseLaszipVlr, ReadsTheFieldsAndChecksThemAgainstTheHeader) {
  // simple.laz's VLR: compressor 2, LASzip 2.2, chunks of 50000, items
  // POINT10, GPSTIME11, RGB12 (v2).
  const std::string b = [] {
    std::ifstream in(SharedData("las-formats/simple.laz"), std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)),
                       std::istreambuf_iterator<char>());
  }();
  const std::string vlr = b.substr(227 + 54, 52);
  auto v = ParseLaszipVlr(vlr, 227, 3, 34);
  ASSERT_OK(v);
  EXPECT_EQ(v->compressor, 2);
  EXPECT_EQ(v->version_major, 2);
  EXPECT_EQ(v->chunk_size, 50000u);
  ASSERT_EQ(v->items.size(), 3u);
  EXPECT_EQ(v->items[1].type, static_cast<uint16_t>(LazItemType::kGpsTime11));
  EXPECT_EQ(v->items[2].size, 6);
  // The same VLR does not fit other headers.
  EXPECT_THAT(ParseLaszipVlr(vlr, 227, 1, 28),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("does not have at that place")));
  EXPECT_THAT(ParseLaszipVlr(vlr, 227, 3, 36),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("record length is 36")));
  EXPECT_THAT(ParseLaszipVlr(vlr, 227, 6, 34),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("does not go with point format 6")));
  EXPECT_THAT(ParseLaszipVlr(vlr.substr(0, 20), 227, 3, 34),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("fewer than the 34")));
  std::string zero_chunk = vlr;
  std::memset(zero_chunk.data() + 12, 0, 4);
  EXPECT_THAT(
      ParseLaszipVlr(zero_chunk, 227, 3, 34),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("chunk size 0")));

  // And the decoder opened on it streams the twin's records.
  auto d = LazPointDecoder::Open(SharedData("las-formats/simple.laz"), *v, 333,
                                 1065, 34);
  ASSERT_OK(d);
  EXPECT_EQ((*d)->chunk_count(), 1u);
  std::vector<uint8_t> rec(1065 * 34);
  ASSERT_OK((*d)->Read(1065, rec.data()));
  const std::string las = [] {
    std::ifstream in(SharedData("las-formats/simple.las"), std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)),
                       std::istreambuf_iterator<char>());
  }();
  uint32_t offset;
  std::memcpy(&offset, las.data() + 96, 4);
  EXPECT_EQ(std::memcmp(rec.data(), las.data() + offset, rec.size()), 0);
  // One more point than the file has.
  EXPECT_THAT((*d)->Read(1, rec.data()),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("past the last chunk")));
}

}  // namespace
}  // namespace vantage::io::laz
