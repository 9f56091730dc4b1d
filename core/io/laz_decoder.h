#pragma once

// LAZ (LASzip-compressed LAS) point decoding, written from the LASzip
// specification (laszip.org; Isenburg 2013, "LASzip: lossless compression of
// LiDAR data", PE&RS 79(2)) and the LAS 1.4 R15 specification. See
// docs/laz.md for what is supported and how it was verified.
//
// Supported: chunked compression (compressor 2, "pointwise chunked") with
// POINT10 v2, GPSTIME11 v2, RGB12 v2 and BYTE v2 items (point formats 0-3),
// and layered chunked compression (compressor 3) with POINT14, RGB14,
// RGBNIR14 and BYTE14 v3 or v4 items (point formats 6-8); fixed and variable
// chunk sizes. Refused with InvalidArgument: v1 items (LASzip 1.x),
// un-chunked pointwise files, wave packets, anything else.
//
// Memory is bounded by one chunk (its compressed bytes plus the per-chunk
// models); the chunk table is bounded by the file size.

#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vantage::io {

// LASzip item types (laszip.hpp, LASitem::Type).
enum class LazItemType : uint16_t {
  kByte = 0,
  kPoint10 = 6,
  kGpsTime11 = 7,
  kRgb12 = 8,
  kWavePacket13 = 9,
  kPoint14 = 10,
  kRgb14 = 11,
  kRgbNir14 = 12,
  kWavePacket14 = 13,
  kByte14 = 14,
};

struct LazItem {
  uint16_t type = 0;
  uint16_t size = 0;  // bytes of this item in the point record
  uint16_t version = 0;
};

// The "laszip encoded" VLR (user id "laszip encoded", record id 22204).
struct LaszipVlr {
  uint16_t compressor = 0;  // 0 none, 1 pointwise, 2 chunked, 3 layered
  uint16_t coder = 0;       // 0 arithmetic
  uint8_t version_major = 0, version_minor = 0;
  uint16_t version_revision = 0;
  uint32_t options = 0;
  uint32_t chunk_size = 0;  // points per chunk; 0xFFFFFFFF = variable
  std::vector<LazItem> items;
};

inline constexpr uint32_t kLazVariableChunkSize = 0xFFFFFFFFu;

// A LAZ file promising more points than this many per compressed byte is
// refused as a decompression bomb. The coder's adaptive models cap a
// symbol's probability at about 1 - 2^-9, so a point costs at least ~0.01
// bits; real airborne LiDAR takes 10-40 bits per point. 64 points per byte
// (0.125 bits per point) is far above any survey and bounds both decode time
// and the points a hostile file can make a caller store.
inline constexpr uint64_t kLazMaxPointsPerByte = 64;

// Parses the VLR payload `data` (found at file byte offset `vlr_offset`, for
// messages) and checks it against the LAS header's point format and record
// length: the items must be the ones the format implies (plus optional extra
// bytes) and their sizes must add up to `record_length`.
absl::StatusOr<LaszipVlr> ParseLaszipVlr(const std::string& data,
                                         uint64_t vlr_offset, int point_format,
                                         int record_length);

// Streams the point records of a LAZ file chunk by chunk. Open reads and
// validates the chunk table (every chunk inside the file, before the table,
// point counts adding up to the header's); Read decodes records in file
// order. Every error is InvalidArgument naming the chunk and its byte
// offset; after an error the decoder stays failed.
//
// Not thread safe; one decoder per thread.
class LazPointDecoder {
 public:
  static absl::StatusOr<std::unique_ptr<LazPointDecoder>> Open(
      const std::string& path, const LaszipVlr& vlr, uint64_t offset_to_points,
      uint64_t point_count, int record_length);
  ~LazPointDecoder();

  // Decodes the next `n` point records (each `record_length` bytes, LAS
  // layout, little-endian) into `out`, which must hold n * record_length
  // bytes. Asking for more points than remain is an error.
  absl::Status Read(size_t n, uint8_t* out);

  size_t chunk_count() const;

 private:
  LazPointDecoder();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vantage::io
