#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/point_cloud.h"

namespace vantage::io {

// The parts of a LAS 1.0-1.4 public header block vantage uses.
struct LasHeader {
  int version_major = 1;
  int version_minor = 2;
  int point_format = 0;      // 0-3 or 6-8
  int record_length = 0;     // bytes per point record (>= the format's)
  uint64_t point_count = 0;  // 64-bit count for LAS 1.4, legacy otherwise
  uint64_t offset_to_points = 0;
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::Vector3d min = Eigen::Vector3d::Zero();  // as stated in the header
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  // ProjectedCSTypeGeoKey (or GeographicTypeGeoKey) from the GeoTIFF keys
  // VLR, when present.
  std::optional<int> epsg;
  // An OGC WKT VLR (LASF_Projection, record 2112) is present; `wkt` is its
  // text without NUL padding or surrounding blanks (may be empty or
  // unreadable: it is passed on as the file wrote it, at most 65,535
  // bytes). WKT in LAS 1.4 extended VLRs is not read.
  bool has_wkt = false;
  std::string wkt;
  // LAZ: the points are LASzip-compressed (bit 7 of the point data format
  // byte); `point_format` and `record_length` are those of the decoded
  // records.
  bool compressed = false;
};

struct LasPoint {
  Eigen::Vector3d position;  // scaled and offset, file CRS units
  uint16_t intensity = 0;
  uint8_t classification = 0;
  uint8_t return_number = 0;
  uint8_t number_of_returns = 0;
};

// Streams the points of a LAS file (point formats 0-3, 6-8), a batch at a
// time, so files larger than memory can be scanned. LAZ (LASzip-compressed)
// files are read transparently, decoded chunk by chunk (core/io/
// laz_decoder.h; memory bounded by one chunk). Errors are InvalidArgument
// and name the byte offset (and for LAZ the chunk).
//
// Not thread safe; one reader per thread.
class LazPointDecoder;

class LasReader {
 public:
  ~LasReader();
  static absl::StatusOr<std::unique_ptr<LasReader>> Open(
      const std::string& path);

  const LasHeader& header() const { return header_; }
  uint64_t file_size() const { return file_size_; }
  // Appends up to `max_points` points to `out`; returns how many (0 at the
  // end).
  absl::StatusOr<size_t> ReadBatch(size_t max_points,
                                   std::vector<LasPoint>* out);
  // Replaces `out` with the next up to `max_points` raw point records
  // (header().record_length bytes each, LAS layout; decoded for LAZ);
  // returns how many (0 at the end).
  absl::StatusOr<size_t> ReadRecords(size_t max_points, std::vector<char>* out);

 private:
  LasReader() = default;
  std::ifstream in_;
  LasHeader header_;
  uint64_t read_ = 0;
  uint64_t file_size_ = 0;
  std::vector<char> buffer_;
  std::unique_ptr<LazPointDecoder> laz_;  // set for LAZ files
};

// Reads a whole LAS or LAZ file into a point cloud; with `classes` non-empty
// only points of those classes are kept.
absl::StatusOr<geometry::PointCloud> ReadLasFile(
    const std::string& path, const std::vector<uint8_t>& classes = {});

// The points of a LAS or LAZ file whose plan position (file CRS) lies in
// [min, max] (closed), in file order: a district tile's crop read while
// streaming, without holding the whole cloud (docs/district.md). Errors as
// ReadLasFile.
absl::StatusOr<geometry::PointCloud> ReadLasFileInBox(
    const std::string& path, const Eigen::Vector2d& min,
    const Eigen::Vector2d& max);

}  // namespace vantage::io
