#include "core/io/laz_decoder.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <filesystem>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/io/laz_entropy.h"
#include "core/io/laz_items.h"

namespace vantage::io {

namespace {

using laz::ArithmeticDecoder;
using laz::Get;
using laz::IntegerDecompressor;
using laz::ItemDecoder;
using laz::ItemName;
using laz::kMaxUnreadAtChunkEnd;

static_assert(std::endian::native == std::endian::little,
              "LAZ decoder assumes little-endian");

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
    auto item = m.layered ? laz::MakeLayeredItemDecoder(it)
                          : laz::MakeChunkedItemDecoder(it, &m.dec);
    if (!item) {
      return absl::InvalidArgumentError(
          StrCat("LAZ item ", ItemName(it.type), " is not supported"));
    }
    m.items.push_back(std::move(item));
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
