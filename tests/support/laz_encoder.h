#pragma once

// A test-only LAZ encoder: LASzip chunked compression with POINT10 v2,
// GPSTIME11 v2, RGB12 v2 and BYTE v2 items (LAS point formats 0-3), and
// layered compression with POINT14 v3, RGB14 v3, RGBNIR14 v3 and BYTE14 v3
// (formats 6-8, laz_encoder14.cc). It is the mirror of
// core/io/laz_decoder.cc, used to round-trip random points
// and to make LAZ versions of the shared LAS samples; the decoder's
// correctness against LASzip itself is checked on the LASzip-written twins
// in ../shared/data/las-formats.
//
// The encoder may use only part of the code space (GPS time is coded as a
// 32-bit difference or a full 64-bit value, never with the multipliers or
// sequence switches LASzip also uses): any valid stream is decodable, and
// the twins cover the rest.

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace vantage::testing {

struct LazWriteOptions {
  // Points per chunk (fixed chunk size), unless variable_chunk_counts is
  // set: then the chunk table lists these counts (they must add up to the
  // point count).
  uint32_t chunk_size = 50000;
  std::vector<uint32_t> variable_chunk_counts;
  // Test hooks for hostile files.
  int32_t table_bytes_delta = 0;  // added to every chunk's table size
  // With variable chunks: point counts the table claims instead of the
  // encoded ones (the header's count is set to their sum).
  std::vector<uint32_t> table_counts_override;
  bool table_pointer_at_end = false;  // -1 at the start, pointer at the end
  // Item version of the layered items (formats 6-8): 3 or 4.
  int layered_version = 3;
  // Junk bytes appended to every chunk and counted in its table size.
  uint32_t chunk_padding = 0;
};

// Re-encodes a whole LAS file (`las`, its bytes; point format 0-3 or 6-8,
// no EVLRs) as LAZ and returns the LAZ file's bytes: same header (format byte
// with bit 7 set, one more VLR, offsets moved), the VLRs, then the "laszip
// encoded" VLR, the chunk table pointer, the chunks and the chunk table.
absl::StatusOr<std::string> EncodeLaz(const std::string& las,
                                      const LazWriteOptions& options = {});

// A LAS 1.2 (formats 0-3) or 1.4 (formats 6-8) file of point format
// `format` holding `records` (each `record_length` bytes), scale 0.01,
// offset 0, bbox from the records.
std::string MakeLas(int format, int record_length,
                    const std::vector<char>& records);

}  // namespace vantage::testing
