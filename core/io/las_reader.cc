#include "core/io/las_reader.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/io/laz_decoder.h"

namespace vantage::io {

namespace {

// Little-endian field readers over a byte buffer (LAS is little-endian; so
// is every machine vantage runs on, checked below).
static_assert(std::endian::native == std::endian::little,
              "LAS reader assumes little-endian");

template <typename T>
T Get(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

int MinRecordLength(int format) {
  switch (format) {
    case 0:
      return 20;
    case 1:
      return 28;
    case 2:
      return 26;
    case 3:
      return 34;
    case 6:
      return 30;
    case 7:
      return 36;
    case 8:
      return 38;
    default:
      return -1;
  }
}

constexpr uint16_t kGeoKeyDirectory = 34735;
constexpr uint16_t kWktRecord = 2112;
constexpr uint16_t kLaszipRecord = 22204;

// GeoKeyDirectoryTag: header (4 x u16) then entries (key, location, count,
// value). ProjectedCSTypeGeoKey = 3072, GeographicTypeGeoKey = 2048.
std::optional<int> EpsgFromGeoKeys(const std::string& data) {
  if (data.size() < 8) return std::nullopt;
  const uint16_t n = Get<uint16_t>(data.data() + 6);
  std::optional<int> geographic;
  for (uint16_t i = 0; i < n && 8 + (i + 1) * 8u <= data.size(); ++i) {
    const char* e = data.data() + 8 + i * 8;
    const uint16_t key = Get<uint16_t>(e);
    const uint16_t loc = Get<uint16_t>(e + 2);
    const uint16_t value = Get<uint16_t>(e + 6);
    if (loc != 0 || value == 0 || value == 32767) continue;
    if (key == 3072) return value;
    if (key == 2048) geographic = value;
  }
  return geographic;
}

}  // namespace

LasReader::~LasReader() = default;

absl::StatusOr<std::unique_ptr<LasReader>> LasReader::Open(
    const std::string& path) {
  std::unique_ptr<LasReader> r(new LasReader());
  r->in_.open(path, std::ios::binary);
  if (!r->in_) return absl::NotFoundError(StrCat("cannot open ", path));
  // Every size the header declares is checked against the file's before
  // anything is allocated or read for it: a 439-byte file must not be able
  // to ask for gigabytes.
  std::error_code ec;
  const uint64_t file_size = std::filesystem::file_size(path, ec);
  if (ec)
    return absl::InvalidArgumentError(
        StrCat("cannot determine the size of ", path, ": ", ec.message()));
  char h[375] = {0};
  r->in_.read(h, sizeof(h));
  const auto got = static_cast<size_t>(r->in_.gcount());
  r->in_.clear();
  if (got < 227 || std::memcmp(h, "LASF", 4) != 0) {
    return absl::InvalidArgumentError(
        "not a LAS file: no 'LASF' signature and 227-byte header at byte "
        "offset 0");
  }
  LasHeader& hd = r->header_;
  hd.version_major = static_cast<uint8_t>(h[24]);
  hd.version_minor = static_cast<uint8_t>(h[25]);
  if (hd.version_major != 1 || hd.version_minor > 4) {
    return absl::InvalidArgumentError(
        StrCat("unsupported LAS version ", hd.version_major, ".",
               hd.version_minor, " at byte offset 24 (supported: 1.0-1.4)"));
  }
  const uint16_t header_size = Get<uint16_t>(h + 94);
  hd.offset_to_points = Get<uint32_t>(h + 96);
  const uint32_t num_vlrs = Get<uint32_t>(h + 100);
  const uint8_t format_byte = static_cast<uint8_t>(h[104]);
  // LASzip sets bit 7 (and bit 6, for old readers) of the format byte.
  hd.compressed = (format_byte & 0x80) != 0;
  hd.point_format = format_byte & 0x3F;
  hd.record_length = Get<uint16_t>(h + 105);
  const int min_len = MinRecordLength(hd.point_format);
  if (min_len < 0) {
    return absl::InvalidArgumentError(
        StrCat("unsupported LAS point format ", hd.point_format,
               " at byte offset 104 (supported: 0-3, 6-8)"));
  }
  if (hd.record_length < min_len) {
    return absl::InvalidArgumentError(
        StrCat("point record length ", hd.record_length,
               " at byte offset 105 is shorter than the ", min_len,
               " bytes of point format ", hd.point_format));
  }
  hd.point_count = Get<uint32_t>(h + 107);
  if (hd.version_minor >= 4 && header_size >= 375 && got >= 375) {
    const uint64_t count64 = Get<uint64_t>(h + 247);
    if (count64 > 0) hd.point_count = count64;
  }
  for (int i = 0; i < 3; ++i) {
    hd.scale[i] = Get<double>(h + 131 + 8 * i);
    hd.offset[i] = Get<double>(h + 155 + 8 * i);
    hd.max[i] = Get<double>(h + 179 + 16 * i);
    hd.min[i] = Get<double>(h + 187 + 16 * i);
  }
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(hd.scale[i]) || hd.scale[i] == 0 ||
        !std::isfinite(hd.offset[i])) {
      return absl::InvalidArgumentError(
          StrCat("invalid scale/offset in the LAS header (byte offset ",
                 131 + 8 * i, ")"));
    }
    // Positions are int32 * scale + offset: if the extreme int32 gives a
    // finite double, every point does (a scale of 1e300 does not).
    if (!std::isfinite(std::abs(hd.scale[i]) * 2147483648.0 +
                       std::abs(hd.offset[i]))) {
      return absl::InvalidArgumentError(
          StrCat("LAS scale ", hd.scale[i], " and offset ", hd.offset[i],
                 " (byte offsets ", 131 + 8 * i, ", ", 155 + 8 * i,
                 ") give non-finite coordinates"));
    }
  }
  if (header_size < 227 || header_size > file_size) {
    return absl::InvalidArgumentError(
        StrCat("invalid LAS header size ", header_size,
               " at byte offset 94 (at least 227, at most the file's ",
               file_size, " bytes)"));
  }
  if (hd.offset_to_points < header_size || hd.offset_to_points > file_size) {
    return absl::InvalidArgumentError(
        StrCat("invalid offset to point data ", hd.offset_to_points,
               " at byte offset 96 (header size ", header_size, ", file size ",
               file_size, ")"));
  }
  uint64_t point_bytes = 0, need = 0;
  if (__builtin_mul_overflow(hd.point_count,
                             static_cast<uint64_t>(hd.record_length),
                             &point_bytes) ||
      __builtin_add_overflow(hd.offset_to_points, point_bytes, &need) ||
      (need > file_size && !hd.compressed)) {
    return absl::InvalidArgumentError(
        StrCat("truncated LAS file: the header promises ", hd.point_count,
               " points of ", hd.record_length, " bytes from byte offset ",
               hd.offset_to_points, " but the file has ", file_size, " bytes"));
  }
  // VLRs: 54-byte headers after the public header, all before the points.
  uint64_t pos = header_size;
  std::optional<std::pair<std::string, uint64_t>> laszip_vlr;
  for (uint32_t i = 0; i < num_vlrs; ++i) {
    if (pos + 54 > hd.offset_to_points) {
      return absl::InvalidArgumentError(StrCat(
          "the header declares ", num_vlrs, " VLRs but VLR ", i,
          " at byte offset ", pos, " does not fit before the point data at ",
          hd.offset_to_points));
    }
    char vh[54];
    r->in_.seekg(static_cast<std::streamoff>(pos));
    r->in_.read(vh, sizeof(vh));
    if (r->in_.gcount() != 54) {
      return absl::InvalidArgumentError(
          StrCat("LAS file ends inside VLR ", i, " at byte offset ", pos));
    }
    const std::string user(vh + 2, strnlen(vh + 2, 16));
    const uint16_t record_id = Get<uint16_t>(vh + 18);
    const uint16_t length = Get<uint16_t>(vh + 20);
    if (pos + 54 + length > hd.offset_to_points) {
      return absl::InvalidArgumentError(StrCat(
          "VLR ", i, " at byte offset ", pos, ": its ", length,
          " bytes of data run past the point data at ", hd.offset_to_points));
    }
    if (user == "LASF_Projection" && record_id == kGeoKeyDirectory) {
      std::string data(length, '\0');
      r->in_.read(data.data(), length);
      hd.epsg = EpsgFromGeoKeys(data);
    } else if (user == "LASF_Projection" && record_id == kWktRecord) {
      // OGC coordinate system WKT (LAS 1.4 R15 section 2.5, record 2112):
      // a NUL-terminated string, often NUL padded. The 16-bit record length
      // was checked above to end before the point data, inside the file.
      std::string data(length, '\0');
      r->in_.read(data.data(), length);
      data.resize(strnlen(data.data(), data.size()));
      hd.has_wkt = true;
      hd.wkt = std::string(StripWhitespace(data));
    } else if (user == "laszip encoded" && record_id == kLaszipRecord &&
               hd.compressed) {
      std::string data(length, '\0');
      r->in_.read(data.data(), length);
      laszip_vlr.emplace(std::move(data), pos);
    }
    pos += 54 + length;
  }
  // LAS 1.4 EVLRs follow the point data: each 60-byte header and its data
  // must lie inside the file, or the file was cut short (the points of a
  // LAZ file can decode fine while its EVLRs are gone).
  if (hd.version_minor >= 4 && header_size >= 375 && got >= 375) {
    const uint32_t num_evlrs = Get<uint32_t>(h + 243);
    uint64_t at = Get<uint64_t>(h + 235);
    for (uint32_t i = 0; i < num_evlrs; ++i) {
      char eh[60];
      r->in_.clear();
      r->in_.seekg(static_cast<std::streamoff>(at));
      if (at < hd.offset_to_points || at > file_size || file_size - at < 60 ||
          !r->in_.read(eh, sizeof(eh))) {
        return absl::InvalidArgumentError(
            StrCat("truncated LAS file: EVLR ", i, " of ", num_evlrs,
                   " at byte offset ", at, " does not fit in the file's ",
                   file_size, " bytes"));
      }
      const uint64_t length = Get<uint64_t>(eh + 20);
      if (length > file_size - at - 60) {
        return absl::InvalidArgumentError(
            StrCat("truncated LAS file: EVLR ", i, " at byte offset ", at,
                   " has ", length, " bytes of data but the file ends ",
                   file_size - at - 60, " bytes after its header"));
      }
      at += 60 + length;
    }
  }
  r->file_size_ = file_size;
  if (hd.compressed) {
    if (!laszip_vlr) {
      return absl::InvalidArgumentError(
          "LAZ file (bit 7 of the point format byte at offset 104 is set) "
          "without a 'laszip encoded' VLR (record 22204)");
    }
    ASSIGN_OR_RETURN(const LaszipVlr vlr,
                     ParseLaszipVlr(laszip_vlr->first, laszip_vlr->second,
                                    hd.point_format, hd.record_length));
    ASSIGN_OR_RETURN(r->laz_,
                     LazPointDecoder::Open(path, vlr, hd.offset_to_points,
                                           hd.point_count, hd.record_length));
    return r;
  }
  r->in_.clear();
  r->in_.seekg(static_cast<std::streamoff>(hd.offset_to_points));
  return r;
}

absl::StatusOr<size_t> LasReader::ReadRecords(size_t max_points,
                                              std::vector<char>* out) {
  const uint64_t left = header_.point_count - read_;
  const size_t n = static_cast<size_t>(std::min<uint64_t>(left, max_points));
  const size_t rl = static_cast<size_t>(header_.record_length);
  out->resize(n * rl);
  if (n == 0) return size_t{0};
  if (laz_) {
    RETURN_IF_ERROR(laz_->Read(n, reinterpret_cast<uint8_t*>(out->data())));
  } else if (in_.read(out->data(), static_cast<std::streamsize>(out->size()));
             static_cast<size_t>(in_.gcount()) != out->size()) {
    return absl::InvalidArgumentError(StrCat(
        "LAS file ends inside point ",
        read_ + static_cast<uint64_t>(in_.gcount()) / rl, " (byte offset ",
        header_.offset_to_points + read_ * rl +
            static_cast<uint64_t>(in_.gcount()),
        ")"));
  }
  read_ += n;
  return n;
}

absl::StatusOr<size_t> LasReader::ReadBatch(size_t max_points,
                                            std::vector<LasPoint>* out) {
  ASSIGN_OR_RETURN(const size_t n, ReadRecords(max_points, &buffer_));
  const size_t rl = static_cast<size_t>(header_.record_length);
  const uint64_t first = read_ - n;
  const bool extended = header_.point_format >= 6;
  for (size_t i = 0; i < n; ++i) {
    const char* p = buffer_.data() + i * rl;
    LasPoint pt;
    pt.position = {
        Get<int32_t>(p) * header_.scale.x() + header_.offset.x(),
        Get<int32_t>(p + 4) * header_.scale.y() + header_.offset.y(),
        Get<int32_t>(p + 8) * header_.scale.z() + header_.offset.z()};
    if (!pt.position.allFinite()) {
      // Unreachable after Open's scale check; kept so that no caller's bbox
      // can ever become inf.
      return absl::InvalidArgumentError(
          StrCat("point ", first + i, ": non-finite coordinate"));
    }
    pt.intensity = Get<uint16_t>(p + 12);
    const uint8_t ret = static_cast<uint8_t>(p[14]);
    if (extended) {
      pt.return_number = ret & 0x0F;
      pt.number_of_returns = ret >> 4;
      pt.classification = static_cast<uint8_t>(p[16]);
    } else {
      pt.return_number = ret & 0x07;
      pt.number_of_returns = (ret >> 3) & 0x07;
      pt.classification = static_cast<uint8_t>(p[15]) & 0x1F;
    }
    out->push_back(pt);
  }
  return n;
}

namespace {

// Streams every point of `reader` through `add`, 65,536 at a time, so a
// reader of any size costs one batch of memory beyond the output.
template <class Add>
absl::Status ForEachPoint(LasReader& reader, Add add) {
  std::vector<LasPoint> batch;
  while (true) {
    batch.clear();
    ASSIGN_OR_RETURN(const size_t n, reader.ReadBatch(1 << 16, &batch));
    if (n == 0) return absl::OkStatus();
    for (const auto& p : batch) add(p);
  }
}

}  // namespace

absl::StatusOr<geometry::PointCloud> ReadLasFile(
    const std::string& path, const std::vector<uint8_t>& classes) {
  ASSIGN_OR_RETURN(auto reader, LasReader::Open(path));
  geometry::PointCloud cloud;
  // For LAZ the count is bounded by the chunk table (at most
  // kLazMaxPointsPerByte per byte), not by the file size as for LAS: reserve
  // no more than the file has bytes and let a real cloud grow from there.
  if (classes.empty()) {
    cloud.Reserve(static_cast<size_t>(
        std::min(reader->header().point_count, reader->file_size())));
  }
  bool keep[256];
  std::fill(keep, keep + 256, classes.empty());
  for (const uint8_t c : classes) keep[c] = true;
  RETURN_IF_ERROR(ForEachPoint(*reader, [&](const LasPoint& p) {
    if (keep[p.classification]) cloud.Add(p.position, p.classification);
  }));
  return cloud;
}

absl::StatusOr<geometry::PointCloud> ReadLasFileInBox(
    const std::string& path, const Eigen::Vector2d& min,
    const Eigen::Vector2d& max) {
  ASSIGN_OR_RETURN(auto reader, LasReader::Open(path));
  geometry::PointCloud cloud;
  RETURN_IF_ERROR(ForEachPoint(*reader, [&](const LasPoint& p) {
    const Eigen::Vector3d& q = p.position;
    if (q.x() < min.x() || q.y() < min.y() || q.x() > max.x() ||
        q.y() > max.y())
      return;
    cloud.Add(q, p.classification);
  }));
  return cloud;
}

}  // namespace vantage::io
