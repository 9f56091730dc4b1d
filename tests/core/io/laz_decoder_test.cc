#include "core/io/laz_decoder.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/io/las_reader.h"
#include "tests/core/io/address_space_limit.h"
#include "tests/support/laz_encoder.h"
#include "tests/support/status_matchers.h"
#include "tests/support/temp_dir.h"

namespace vantage::io {
namespace {

using ::testing::HasSubstr;
using ::vantage::testing::EncodeLaz;
using ::vantage::testing::LazWriteOptions;
using ::vantage::testing::MakeLas;
using ::vantage::testing::SharedData;
using ::vantage::testing::StatusIs;
using ::vantage::testing::TempDir;

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)),
                     std::istreambuf_iterator<char>());
}

// Every raw point record of a LAS or LAZ file, through LasReader.
absl::StatusOr<std::vector<char>> AllRecords(const std::string& path,
                                             size_t batch = 1000) {
  auto r = LasReader::Open(path);
  if (!r.ok()) return r.status();
  std::vector<char> all, part;
  while (true) {
    auto n = (*r)->ReadRecords(batch, &part);
    if (!n.ok()) return n.status();
    if (*n == 0) break;
    all.insert(all.end(), part.begin(), part.end());
  }
  return all;
}

// The twin's point records straight from its bytes (an oracle that does not
// go through the reader).
std::vector<char> RawLasRecords(const std::string& path) {
  const std::string b = Bytes(path);
  uint32_t offset;
  std::memcpy(&offset, b.data() + 96, 4);
  uint16_t rl;
  std::memcpy(&rl, b.data() + 105, 2);
  uint64_t count = 0;
  uint32_t legacy;
  std::memcpy(&legacy, b.data() + 107, 4);
  count = legacy;
  if (b[25] >= 4) {
    uint64_t c64;
    std::memcpy(&c64, b.data() + 247, 8);
    if (c64) count = c64;
  }
  return std::vector<char>(b.begin() + offset, b.begin() + offset + count * rl);
}

struct Twin {
  const char* laz;
  const char* las;
  int format;
};
const Twin kTwins[] = {
    {"las-formats/simple.laz", "las-formats/simple.las", 3},
    {"las-formats/1_4_w_evlr.laz", "las-formats/1_4_w_evlr.las", 6},
};

TEST(LazDecoder, TwinsDecodeToTheSameRecordsBitForBit) {
  for (const Twin& t : kTwins) {
    auto laz = LasReader::Open(SharedData(t.laz));
    ASSERT_OK(laz) << t.laz;
    EXPECT_TRUE((*laz)->header().compressed);
    EXPECT_EQ((*laz)->header().point_format, t.format);
    const std::vector<char> want = RawLasRecords(SharedData(t.las));
    ASSERT_FALSE(want.empty());
    // Several batch sizes, so batches straddle chunk boundaries.
    for (const size_t batch :
         {size_t{1}, size_t{7}, size_t{1000}, size_t{1} << 20}) {
      auto got = AllRecords(SharedData(t.laz), batch);
      ASSERT_OK(got) << t.laz;
      ASSERT_EQ(got->size(), want.size()) << t.laz;
      size_t first_diff = 0;
      while (first_diff < want.size() && (*got)[first_diff] == want[first_diff])
        ++first_diff;
      EXPECT_EQ(first_diff, want.size())
          << t.laz << ": first differing byte " << first_diff << " (record "
          << first_diff / (*laz)->header().record_length << ")";
    }
  }
}

TEST(LazDecoder, ReadLasFileGivesTheTwinsCloud) {
  for (const Twin& t : kTwins) {
    auto a = ReadLasFile(SharedData(t.laz));
    auto b = ReadLasFile(SharedData(t.las));
    ASSERT_OK(a);
    ASSERT_OK(b);
    ASSERT_EQ(a->size(), b->size());
    EXPECT_EQ(a->classification, b->classification);
    for (size_t i = 0; i < a->size(); ++i) {
      ASSERT_EQ(a->points[i], b->points[i]) << t.laz << " point " << i;
    }
  }
}

// Decodes the whole file at `path`; the status of the first failure.
absl::Status DecodeAll(const std::string& path) {
  return AllRecords(path, 4096).status();
}

// Thousands of hostile files are written below; a small-file write costs
// milliseconds on a disk and microseconds in /dev/shm.
class ScratchDir {
 public:
  ScratchDir() {
    std::string tmpl = "/dev/shm/vantage-laz-XXXXXX";
    if (::mkdtemp(tmpl.data()) != nullptr) path_ = tmpl;
  }
  ~ScratchDir() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  std::string File(const std::string& name) const {
    return path_.empty() ? fallback_.File(name) : path_ + "/" + name;
  }

 private:
  std::string path_;
  TempDir fallback_;
};

class LazFiles : public ::testing::Test {
 protected:
  std::string Write(const std::string& bytes, const std::string& name = "x") {
    const std::string p = dir_.File(name + ".laz");
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  std::string simple_ = Bytes(SharedData("las-formats/simple.laz"));
  std::string evlr_ = Bytes(SharedData("las-formats/1_4_w_evlr.laz"));
  ScratchDir dir_;
};

// Random records of point format `format` (+ `extra` extra bytes): a
// scan-like walk (small steps, runs of repeats, occasional jumps) so that
// every changed-value branch and residual size class is hit.
std::vector<char> RandomRecords(int format, int extra, size_t n, uint32_t seed,
                                int* record_length) {
  const int base = format == 0 ? 20 : format == 1 ? 28 : format == 2 ? 26 : 34;
  const int rl = base + extra;
  *record_length = rl;
  std::mt19937 rng(seed);
  std::vector<char> out(n * rl);
  std::vector<uint8_t> rec(rl, 0);
  int32_t xyz[3] = {100000, -5000, 300};
  double t = 1.0e5;
  for (size_t i = 0; i < n; ++i) {
    const uint32_t r = rng();
    if (r % 5 != 0) {  // change something
      for (int a = 0; a < 3; ++a) {
        const uint32_t kind = rng() % 10;
        const int32_t d = kind < 6 ? static_cast<int32_t>(rng() % 21) - 10
                          : kind < 9
                              ? static_cast<int32_t>(rng() % 20001) - 10000
                              : static_cast<int32_t>(rng());
        // Wrapping on purpose (the coder must handle any int32 step),
        // without signed overflow.
        xyz[a] = static_cast<int32_t>(static_cast<uint32_t>(xyz[a]) +
                                      static_cast<uint32_t>(d));
      }
      std::memcpy(rec.data(), xyz, 12);
      if (rng() % 3 == 0) {
        const uint16_t intensity = static_cast<uint16_t>(rng());
        std::memcpy(rec.data() + 12, &intensity, 2);
      }
      if (rng() % 4 == 0) rec[14] = static_cast<uint8_t>(rng());
      if (rng() % 6 == 0) rec[15] = static_cast<uint8_t>(rng() % 32);
      if (rng() % 7 == 0) rec[16] = static_cast<uint8_t>(rng());
      if (rng() % 8 == 0) rec[17] = static_cast<uint8_t>(rng());
      if (rng() % 9 == 0) {
        const uint16_t ps = static_cast<uint16_t>(rng());
        std::memcpy(rec.data() + 18, &ps, 2);
      }
      int at = 20;
      if (format == 1 || format == 3) {
        const uint32_t kind = rng() % 8;
        if (kind < 5) {
          t += (rng() % 1000) * 1e-6;
        } else if (kind == 5) {
          t += 1e9 * (rng() % 3);  // huge jump: the full-value code
        } else if (kind == 6) {
          t -= 0.5;
        }
        std::memcpy(rec.data() + at, &t, 8);
        at += 8;
      }
      if (format == 2 || format == 3) {
        for (int c = 0; c < 3; ++c) {
          if (rng() % 3 == 0) {
            const uint16_t v = static_cast<uint16_t>(rng());
            std::memcpy(rec.data() + at + 2 * c, &v, 2);
          }
        }
        if (rng() % 4 == 0) {  // grey: R = G = B
          std::memcpy(rec.data() + at + 2, rec.data() + at, 2);
          std::memcpy(rec.data() + at + 4, rec.data() + at, 2);
        }
        at += 6;
      }
      for (int e = 0; e < extra; ++e) {
        if (rng() % 2) rec[at + e] = static_cast<uint8_t>(rng());
      }
    }
    std::memcpy(out.data() + i * rl, rec.data(), rl);
  }
  return out;
}

TEST_F(LazFiles, RandomPointsRoundTripThroughTheTestEncoder) {
  for (const int format : {0, 1, 2, 3}) {
    for (const int extra : {0, 3}) {
      int rl = 0;
      const std::vector<char> records =
          RandomRecords(format, extra, 3000, 17 + format * 10 + extra, &rl);
      const std::string las = MakeLas(format, rl, records);
      struct Plan {
        LazWriteOptions options;
        const char* name;
      };
      std::vector<Plan> plans(5);
      plans[0] = {{}, "one chunk"};
      plans[1].options.chunk_size = 50;
      plans[1].name = "50-point chunks";
      plans[2].options.chunk_size = 777;
      plans[2].name = "777-point chunks";
      plans[3].options.variable_chunk_counts = {1, 1, 1500, 2, 1, 1495};
      plans[3].name = "variable chunks";
      plans[4].options.chunk_size = 1000;
      plans[4].options.table_pointer_at_end = true;
      plans[4].name = "table pointer at the end";
      for (const Plan& plan : plans) {
        auto laz = EncodeLaz(las, plan.options);
        ASSERT_OK(laz);
        const std::string path = Write(*laz);
        auto got = AllRecords(path, 333);
        ASSERT_OK(got) << "format " << format << " extra " << extra << " "
                       << plan.name;
        EXPECT_TRUE(*got == records)
            << "format " << format << " extra " << extra << " " << plan.name;
      }
    }
  }
}

// Random LAS 1.4 records of format 6-8 (+ `extra` bytes): several scanner
// channels, returns of up to 15, GPS-time steps and jumps, attributes that
// stay constant for long runs (so whole layers are empty in some chunks).
std::vector<char> RandomRecords14(int format, int extra, size_t n,
                                  uint32_t seed, int* record_length) {
  const int base = format == 6 ? 30 : format == 7 ? 36 : 38;
  const int rl = base + extra;
  *record_length = rl;
  std::mt19937 rng(seed);
  std::vector<char> out(n * rl);
  std::vector<uint8_t> rec(rl, 0);
  int32_t xyz[3] = {-700000, 5000, 12};
  double t = 3.0e8;
  for (size_t i = 0; i < n; ++i) {
    const bool quiet = (i / 300) % 2 == 1;  // runs where little changes
    for (int a = 0; a < 3; ++a) {
      const uint32_t kind = rng() % 10;
      const int32_t d = kind < 7 ? static_cast<int32_t>(rng() % 41) - 20
                        : kind < 9
                            ? static_cast<int32_t>(rng() % 200001) - 100000
                            : static_cast<int32_t>(rng());
      xyz[a] = static_cast<int32_t>(static_cast<uint32_t>(xyz[a]) +
                                    static_cast<uint32_t>(d));  // wraps
    }
    std::memcpy(rec.data(), xyz, 12);
    if (!quiet) {
      if (rng() % 3 == 0) {
        const uint16_t v = static_cast<uint16_t>(rng());
        std::memcpy(rec.data() + 12, &v, 2);
      }
      if (rng() % 3 == 0) {  // return number / count, incl. odd pairs
        const uint8_t nr = static_cast<uint8_t>(1 + rng() % 15);
        const uint8_t r =
            static_cast<uint8_t>(rng() % 4 == 0 ? rng() % 16 : 1 + rng() % nr);
        rec[14] = static_cast<uint8_t>(r | (nr << 4));
      }
      if (rng() % 5 == 0) rec[15] = static_cast<uint8_t>(rng());  // + channel
      if (rng() % 6 == 0) rec[16] = static_cast<uint8_t>(rng());
      if (rng() % 7 == 0) rec[17] = static_cast<uint8_t>(rng());
      if (rng() % 5 == 0) {
        const int16_t sa = static_cast<int16_t>(rng());
        std::memcpy(rec.data() + 18, &sa, 2);
      }
      if (rng() % 9 == 0) {
        const uint16_t ps = static_cast<uint16_t>(rng());
        std::memcpy(rec.data() + 20, &ps, 2);
      }
      const uint32_t kind = rng() % 8;
      if (kind < 5) t += (rng() % 1000) * 1e-6;
      if (kind == 5) t += 1e9;
      if (kind == 6) t -= 1.0;
      std::memcpy(rec.data() + 22, &t, 8);
      for (int b = 30; b < rl; ++b) {
        if (rng() % 3 == 0) rec[b] = static_cast<uint8_t>(rng());
      }
    }
    std::memcpy(out.data() + i * rl, rec.data(), rl);
  }
  return out;
}

TEST_F(LazFiles, LayeredFormatsRoundTripThroughTheTestEncoder) {
  // The LASzip-written twin covers format 6 without extra bytes on one
  // scanner channel; these cover 6, 7 and 8, extra bytes, channel switches
  // and empty layers, against the test encoder.
  for (const int format : {6, 7, 8}) {
    for (const int extra : {0, 2}) {
      int rl = 0;
      const std::vector<char> records =
          RandomRecords14(format, extra, 2400, 40 + format * 3 + extra, &rl);
      for (const uint32_t chunk : {50000u, 500u, 301u}) {
        for (const int version : {3, 4}) {
          LazWriteOptions o;
          o.chunk_size = chunk;
          o.layered_version = version;
          auto laz = EncodeLaz(MakeLas(format, rl, records), o);
          ASSERT_OK(laz);
          const std::string path = Write(*laz);
          auto r = LasReader::Open(path);
          ASSERT_OK(r);
          EXPECT_EQ((*r)->header().point_format, format);
          const std::string what = "format " + std::to_string(format) +
                                   " extra " + std::to_string(extra) +
                                   " chunk " + std::to_string(chunk) + " v" +
                                   std::to_string(version);
          auto got = AllRecords(path, 250);
          ASSERT_OK(got) << what;
          ASSERT_EQ(got->size(), records.size());
          size_t first_diff = 0;
          while (first_diff < records.size() &&
                 (*got)[first_diff] == records[first_diff])
            ++first_diff;
          EXPECT_EQ(first_diff, records.size())
              << what << ": record " << first_diff / rl << " byte "
              << first_diff % rl;
        }
      }
    }
  }
}

TEST_F(LazFiles, LayeredV3AndV4DifferOnlyInTheContextSwitch) {
  // The same points coded as v3 and as v4 items decode the same, but
  // decoding one as the other does not once a record switches back to a
  // scanner channel already in use (the rule LastContext encodes).
  int rl = 0;
  const std::vector<char> records = RandomRecords14(7, 2, 2400, 99, &rl);
  LazWriteOptions o;
  o.layered_version = 3;
  auto v3 = EncodeLaz(MakeLas(7, rl, records), o);
  ASSERT_OK(v3);
  // Relabel the v3 stream's items as v4: the VLR's item versions, at
  // 34 + 6 * i + 4 of the VLR payload (after the 375-byte header and the
  // 54-byte VLR header).
  std::string relabelled = *v3;
  for (int i = 0; i < 3; ++i) relabelled[375 + 54 + 34 + 6 * i + 4] = 4;
  auto same = AllRecords(Write(*v3, "v3"));
  ASSERT_OK(same);
  EXPECT_TRUE(*same == records);
  auto other = AllRecords(Write(relabelled, "v4"));
  EXPECT_TRUE(!other.ok() || *other != records);
}

TEST_F(LazFiles, EncodedAhn3CropDecodesToItsRecords) {
  const std::string las_path =
      SharedData("ahn3-delft/ahn3_crop_84880_447480_100m.las");
  auto laz = EncodeLaz(Bytes(las_path));
  ASSERT_OK(laz);
  // The encoder is worth having only if it compresses like LASzip does.
  EXPECT_LT(laz->size() * 3, Bytes(las_path).size());
  const std::string path = Write(*laz);
  auto got = AllRecords(path);
  ASSERT_OK(got);
  EXPECT_TRUE(*got == RawLasRecords(las_path));
  auto a = ReadLasFile(path, {6});
  auto b = ReadLasFile(las_path, {6});
  ASSERT_OK(a);
  ASSERT_OK(b);
  EXPECT_EQ(a->points, b->points);
}

// Runs `check` and fails the test if it takes more than `seconds` (a
// hostile file must never make the reader hang).
template <typename F>
void WithinSeconds(double seconds, F check, const std::string& what) {
  const auto start = std::chrono::steady_clock::now();
  check();
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  EXPECT_LT(s, seconds) << what;
}

TEST_F(LazFiles, EveryTruncationIsRefused) {
  for (const std::string* file : {&simple_, &evlr_}) {
    // Every prefix of the first 4 KB, then every 61st length to the end.
    std::vector<size_t> lengths;
    for (size_t n = 0; n < std::min<size_t>(4096, file->size()); ++n)
      lengths.push_back(n);
    for (size_t n = 4096; n < file->size(); n += 61) lengths.push_back(n);
    WithinSeconds(
        20.0,
        [&] {
          for (const size_t n : lengths) {
            const std::string path = Write(file->substr(0, n));
            ASSERT_THAT(
                DecodeAll(path),
                StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_))
                << "prefix of " << n << " of " << file->size() << " bytes";
          }
        },
        "truncations");
  }
}

TEST_F(LazFiles, ACutInsideAChunkIsRefusedNamingTheChunk) {
  int rl = 0;
  const std::vector<char> records = RandomRecords(3, 0, 3000, 5, &rl);
  LazWriteOptions o;
  o.chunk_size = 1000;
  auto laz = EncodeLaz(MakeLas(3, rl, records), o);
  ASSERT_OK(laz);
  uint32_t offset;
  std::memcpy(&offset, laz->data() + 96, 4);
  // Remove 200 bytes from the middle of the data and move the chunk table
  // pointer with them, as if a transfer had dropped a block: the table's
  // sizes no longer fit.
  int64_t table;
  std::memcpy(&table, laz->data() + offset, 8);
  const size_t cut_at = static_cast<size_t>(offset + (table - offset) / 2);
  std::string cut = laz->substr(0, cut_at) + laz->substr(cut_at + 200);
  table -= 200;
  std::memcpy(cut.data() + offset, &table, 8);
  EXPECT_THAT(
      DecodeAll(Write(cut)),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("do not fit")));
  // A table that claims each chunk is 40 bytes shorter than it is: the
  // decoder runs past its chunk's bytes.
  o.table_bytes_delta = -40;
  auto short_table = EncodeLaz(MakeLas(3, rl, records), o);
  ASSERT_OK(short_table);
  EXPECT_THAT(DecodeAll(Write(*short_table)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("LAZ chunk 0 (byte offset")));
  // And one that claims 40 bytes more than were written: the stream ends
  // with bytes to spare, or the last chunk does not fit.
  o.table_bytes_delta = 40;
  auto long_table = EncodeLaz(MakeLas(3, rl, records), o);
  ASSERT_OK(long_table);
  EXPECT_THAT(DecodeAll(Write(*long_table)),
              StatusIs(absl::StatusCode::kInvalidArgument, ::testing::_));
}

TEST_F(LazFiles, AChunkWithBytesLeftOverIsRefused) {
  // Every chunk decodes to the right points but carries 8 bytes its stream
  // never reads: only the end-of-chunk consumption check can see that.
  int rl = 0;
  const std::vector<char> records = RandomRecords(1, 0, 1000, 11, &rl);
  LazWriteOptions o;
  o.chunk_size = 400;
  o.chunk_padding = 8;
  auto laz = EncodeLaz(MakeLas(1, rl, records), o);
  ASSERT_OK(laz);
  EXPECT_THAT(DecodeAll(Write(*laz)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("LAZ chunk 0 (byte offset")));
  EXPECT_THAT(DecodeAll(Write(*laz)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("8 bytes of a stream left over")));
  o.chunk_padding = 0;
  ASSERT_OK(DecodeAll(Write(*EncodeLaz(MakeLas(1, rl, records), o))));
}

TEST_F(LazFiles, BitFlipsAreRefusedOrHarmlessNeverACrashOrHang) {
  std::mt19937 rng(20261215);
  int refused = 0, trials = 0;
  int many_refused = 0, many_trials = 0;
  WithinSeconds(
      60.0,
      [&] {
        for (const std::string* file : {&simple_, &evlr_}) {
          for (int trial = 0; trial < 150; ++trial) {
            std::string b = *file;
            const int flips = trial < 100 ? 1 + trial % 4 : 32;
            for (int f = 0; f < flips; ++f) {
              const size_t at = rng() % b.size();
              b[at] = static_cast<char>(b[at] ^ (1 << (rng() % 8)));
            }
            const auto start = std::chrono::steady_clock::now();
            const absl::Status st = DecodeAll(Write(b));
            const double s = std::chrono::duration<double>(
                                 std::chrono::steady_clock::now() - start)
                                 .count();
            ASSERT_LT(s, 2.0) << "trial " << trial;
            // A flip in a raw field (the first point of a chunk, a
            // coordinate offset) can give a different but valid file.
            ASSERT_TRUE(st.ok() ||
                        st.code() == absl::StatusCode::kInvalidArgument)
                << st;
            if (flips == 32) {
              ++many_trials;
              many_refused += !st.ok();
            } else {
              ++trials;
              refused += !st.ok();
            }
          }
        }
      },
      "bit flips");
  // Flips in the compressed stream are caught by the consumption checks,
  // not only flips in the header: most single flips are refused, and a
  // file with 32 flips always is.
  std::printf("1-4 flips anywhere: %d of %d refused; 32 flips: %d of %d\n",
              refused, trials, many_refused, many_trials);
  EXPECT_GT(refused, trials / 2) << refused << " of " << trials;
  EXPECT_EQ(many_refused, many_trials);
}

TEST_F(LazFiles, FlipsInsideTheCompressedPointsAreCaught) {
  // Only the arithmetic-coded bytes (after simple.laz's first raw record,
  // before its chunk table): no header field can give the error away.
  uint32_t offset;
  std::memcpy(&offset, simple_.data() + 96, 4);
  int64_t table;
  std::memcpy(&table, simple_.data() + offset, 8);
  const size_t lo = offset + 8 + 34, hi = static_cast<size_t>(table);
  std::mt19937 rng(7);
  int refused = 0;
  const int kTrials = 200;
  for (int trial = 0; trial < kTrials; ++trial) {
    std::string b = simple_;
    const size_t at = lo + rng() % (hi - lo);
    b[at] = static_cast<char>(b[at] ^ (1 << (rng() % 8)));
    const absl::Status st = DecodeAll(Write(b));
    ASSERT_TRUE(st.ok() || st.code() == absl::StatusCode::kInvalidArgument);
    refused += !st.ok();
  }
  RecordProperty("refused", refused);
  std::printf("single flips in the compressed points: %d of %d refused\n",
              refused, kTrials);
  EXPECT_GT(refused, kTrials * 9 / 10) << refused;
}

TEST_F(LazFiles, ChunkTablePointerOutsideTheFileIsRefused) {
  uint32_t offset;
  std::memcpy(&offset, simple_.data() + 96, 4);
  for (const int64_t bad :
       {int64_t{1} << 40, int64_t{INT64_MAX}, int64_t{INT64_MAX - 4},
        int64_t{-2}, int64_t{0}, static_cast<int64_t>(offset),
        static_cast<int64_t>(simple_.size() - 4)}) {
    std::string b = simple_;
    std::memcpy(b.data() + offset, &bad, 8);
    EXPECT_THAT(
        DecodeAll(Write(b)),
        StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("chunk table")))
        << bad;
  }
  // -1 means "at the end of the file", where simple.laz has no pointer.
  std::string b = simple_;
  const int64_t minus_one = -1;
  std::memcpy(b.data() + offset, &minus_one, 8);
  EXPECT_THAT(DecodeAll(Write(b)), StatusIs(absl::StatusCode::kInvalidArgument,
                                            HasSubstr("chunk table")));
}

TEST_F(LazFiles, HugePointCountsAreRefusedBeforeAllocating) {
  std::string legacy = simple_;
  const uint32_t four_billion = 4000000000u;
  std::memcpy(legacy.data() + 107, &four_billion, 4);
  EXPECT_THAT(DecodeAll(Write(legacy)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("header promises 4000000000")));
  std::string wide = evlr_;
  const uint64_t huge = uint64_t{1} << 60;
  std::memcpy(wide.data() + 247, &huge, 8);
  const std::string path = Write(wide, "wide");
  EXPECT_THAT(ReadLasFile(path).status(),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("1152921504606846976 points")));
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        ::vantage::testing::ExitRefusedQuickly(
            [&] { return ReadLasFile(path).status(); });
      },
      ::testing::ExitedWithCode(0), "INVALID_ARGUMENT");
}

TEST_F(LazFiles, AbsurdChunkCountsAndDecompressionBombsAreRefused) {
  // A chunk table claiming a million chunks.
  uint32_t offset;
  std::memcpy(&offset, simple_.data() + 96, 4);
  int64_t table;
  std::memcpy(&table, simple_.data() + offset, 8);
  std::string many = simple_;
  const uint32_t million = 1000000;
  std::memcpy(many.data() + table + 4, &million, 4);
  EXPECT_THAT(DecodeAll(Write(many)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("1000000 chunks")));
  // Two chunks whose table claims 4 billion points in a few KB.
  int rl = 0;
  const std::vector<char> records = RandomRecords(0, 0, 200, 3, &rl);
  LazWriteOptions o;
  o.variable_chunk_counts = {100, 100};
  o.table_counts_override = {100, 4000000000u};
  auto bomb = EncodeLaz(MakeLas(0, rl, records), o);
  ASSERT_OK(bomb);
  const std::string path = Write(*bomb, "bomb");
  EXPECT_THAT(DecodeAll(path), StatusIs(absl::StatusCode::kInvalidArgument,
                                        HasSubstr("decompression bomb")));
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        ::vantage::testing::ExitRefusedQuickly(
            [&] { return ReadLasFile(path).status(); });
      },
      ::testing::ExitedWithCode(0), "INVALID_ARGUMENT");
}

// The laszip VLR of simple.laz: at 227 + 54, 52 bytes.
constexpr size_t kSimpleVlr = 227 + 54;

TEST_F(LazFiles, BadLaszipVlrsAreRefusedClearly) {
  auto with = [&](auto edit) {
    std::string b = simple_;
    edit(b.data() + kSimpleVlr);
    return DecodeAll(Write(b));
  };
  auto u16 = [](char* p, uint16_t v) { std::memcpy(p, &v, 2); };
  // Point10 item (bytes 34..39: type, size, version) of size 21.
  EXPECT_THAT(with([&](char* v) { u16(v + 36, 21); }),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("POINT10 has size 21")));
  // Version 1 items (LASzip 1.x).
  EXPECT_THAT(
      with([&](char* v) { u16(v + 38, 1); }),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("version 1")));
  // Pointwise (not chunked) compressor.
  EXPECT_THAT(
      with([&](char* v) { u16(v, 1); }),
      StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("pointwise")));
  // An item list that disagrees with the count.
  EXPECT_THAT(with([&](char* v) { u16(v + 32, 9); }),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("bad laszip VLR at byte offset 227")));
  // RGB12 swapped for BYTE: items no longer those of point format 3.
  EXPECT_THAT(with([&](char* v) { u16(v + 46, 0); }),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("does not have at that place")));
  // Items adding up to more than the record length.
  std::string rl = simple_;
  u16(rl.data() + 105, 40);
  EXPECT_THAT(DecodeAll(Write(rl)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("point record length is 40")));
  // No laszip VLR at all (bit 7 set on a plain LAS file).
  std::string plain = Bytes(SharedData("las-formats/simple.las"));
  plain[104] = static_cast<char>(plain[104] | 0x80);
  EXPECT_THAT(DecodeAll(Write(plain)),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("without a 'laszip encoded' VLR")));
}

TEST_F(LazFiles, ReadingStopsAtTheFirstErrorAndStaysFailed) {
  int rl = 0;
  const std::vector<char> records = RandomRecords(1, 0, 2000, 9, &rl);
  LazWriteOptions o;
  o.chunk_size = 500;
  o.table_bytes_delta = -30;
  auto laz = EncodeLaz(MakeLas(1, rl, records), o);
  ASSERT_OK(laz);
  auto r = LasReader::Open(Write(*laz));
  ASSERT_OK(r);
  std::vector<LasPoint> pts;
  absl::Status first;
  for (int i = 0; i < 10 && first.ok(); ++i) {
    first = (*r)->ReadBatch(100, &pts).status();
  }
  EXPECT_THAT(first, StatusIs(absl::StatusCode::kInvalidArgument,
                              HasSubstr("LAZ chunk 0")));
  EXPECT_EQ((*r)->ReadBatch(100, &pts).status(), first);
}

}  // namespace
}  // namespace vantage::io
