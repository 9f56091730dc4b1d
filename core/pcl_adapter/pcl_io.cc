#include "core/pcl_adapter/pcl_io.h"

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include "core/common/status_macros.h"
#include "core/common/strings.h"

namespace vantage::pcl_adapter {

namespace {

// PCL's readers trust their input: its PCD reader segfaults on a file
// without a FIELDS line or with a WIDTH x HEIGHT that wraps 32 bits, and
// both readers size their buffers from the header's point count before
// reading a byte of data (a 130-byte PCD declaring 2e8 points allocates
// 2.4 GB). So the header is parsed and checked here first, against the
// file's size, and only a consistent file is handed to PCL.

// Headers longer than this are refused rather than read line by line
// without bound.
constexpr size_t kMaxHeaderBytes = 64 * 1024;
// PCL stores counts and widths as 32-bit integers.
constexpr uint64_t kMaxCount = std::numeric_limits<int32_t>::max();
// LZF (PCD binary_compressed) expands at most 88-fold: a 3-byte back
// reference copies at most 264 bytes.
constexpr uint64_t kMaxLzfRatio = 88;

// The header: the first lines of the file up to and including the one
// `is_last` accepts. `*body_offset` is the byte where the data starts.
struct HeaderLines {
  std::vector<std::string_view> lines;
  uint64_t body_offset = 0;
  bool ended = false;
};

HeaderLines SplitHeader(const std::string& head,
                        bool (*is_last)(std::string_view)) {
  HeaderLines h;
  size_t pos = 0;
  while (pos < head.size()) {
    const size_t nl = head.find('\n', pos);
    if (nl == std::string::npos) break;  // an incomplete line is not header
    std::string_view line(head.data() + pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    h.lines.push_back(line);
    pos = nl + 1;
    if (is_last(line)) {
      h.ended = true;
      h.body_offset = pos;
      break;
    }
  }
  return h;
}

std::optional<uint64_t> Count(std::string_view word) {
  const auto v = ParseInt(word);
  if (!v || *v < 0) return std::nullopt;
  return static_cast<uint64_t>(*v);
}

// a * b + c, or nullopt on overflow.
std::optional<uint64_t> MulAdd(uint64_t a, uint64_t b, uint64_t c = 0) {
  uint64_t m = 0, r = 0;
  if (__builtin_mul_overflow(a, b, &m) || __builtin_add_overflow(m, c, &r))
    return std::nullopt;
  return r;
}

int PlyTypeBytes(std::string_view t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" ||
      t == "float" || t == "float32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

absl::Status CheckPlyHeader(const std::string& head, uint64_t file_size) {
  if (!head.starts_with("ply\n") && !head.starts_with("ply\r\n")) {
    return absl::InvalidArgumentError(
        "not a PLY file (first line must be 'ply')");
  }
  const HeaderLines h =
      SplitHeader(head, [](std::string_view l) { return l == "end_header"; });
  if (!h.ended) {
    return absl::InvalidArgumentError(
        StrCat("PLY header has no end_header line within its first ",
               kMaxHeaderBytes, " bytes"));
  }
  struct Element {
    std::string name;
    uint64_t count = 0;
    uint64_t min_bytes = 0;  // binary: scalars plus list counts
    uint64_t tokens = 0;     // ascii: one per scalar or list
  };
  std::vector<Element> elements;
  bool ascii = false, has_format = false, has_x = false, has_y = false,
       has_z = false;
  for (size_t n = 1; n < h.lines.size(); ++n) {
    const auto w = SplitWhitespace(h.lines[n]);
    const auto bad = [&](std::string_view what) {
      return absl::InvalidArgumentError(StrCat("PLY header line ", n + 1, " '",
                                               h.lines[n].substr(0, 80),
                                               "': ", what));
    };
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info" ||
        w[0] == "end_header")
      continue;
    if (w[0] == "format") {
      if (w.size() < 2 || (w[1] != "ascii" && w[1] != "binary_little_endian" &&
                           w[1] != "binary_big_endian")) {
        return bad(
            "unknown format (expected ascii, binary_little_endian or "
            "binary_big_endian)");
      }
      ascii = w[1] == "ascii";
      has_format = true;
    } else if (w[0] == "element") {
      const auto c = w.size() == 3 ? Count(w[2]) : std::nullopt;
      if (!c) return bad("expected 'element <name> <non-negative count>'");
      if (*c > kMaxCount) {
        return absl::InvalidArgumentError(
            StrCat("PLY header declares ", *c, " ", w[1].substr(0, 64),
                   " elements; at most ", kMaxCount, " are supported"));
      }
      elements.push_back({std::string(w[1].substr(0, 64)), *c, 0, 0});
    } else if (w[0] == "property") {
      if (elements.empty()) return bad("property before any element");
      Element& e = elements.back();
      if (w.size() == 5 && w[1] == "list") {
        const int count_bytes = PlyTypeBytes(w[2]);
        if (count_bytes == 0)
          return bad(
              StrCat("unknown property type '", w[2].substr(0, 32), "'"));
        if (PlyTypeBytes(w[3]) == 0)
          return bad(
              StrCat("unknown property type '", w[3].substr(0, 32), "'"));
        e.min_bytes += static_cast<uint64_t>(count_bytes);  // an empty list
      } else if (w.size() == 3) {
        const int bytes = PlyTypeBytes(w[1]);
        if (bytes == 0)
          return bad(
              StrCat("unknown property type '", w[1].substr(0, 32), "'"));
        e.min_bytes += static_cast<uint64_t>(bytes);
        if (e.name == "vertex" && (w[2] == "x" || w[2] == "y" || w[2] == "z")) {
          // PCL copies x, y, z into PointXYZ only when they are floats; a
          // double would silently read as 0.
          if (w[1] != "float" && w[1] != "float32") {
            return bad(StrCat(
                "vertex ", w[2],
                " must be a float (vantage reads PLY coordinates as float32)"));
          }
          has_x |= w[2] == "x";
          has_y |= w[2] == "y";
          has_z |= w[2] == "z";
        }
      } else {
        return bad(
            "expected 'property <type> <name>' or 'property list <type> <type> "
            "<name>'");
      }
      ++e.tokens;
    } else {
      return bad("unknown header line");
    }
  }
  if (!has_format)
    return absl::InvalidArgumentError("PLY header has no format line");
  if (!(has_x && has_y && has_z))
    return absl::InvalidArgumentError("PLY header lacks x, y and z fields");
  uint64_t vertices = 0;
  for (const auto& e : elements) vertices += e.name == "vertex" ? e.count : 0;
  if (vertices == 0)
    return absl::InvalidArgumentError("PLY header declares no points");
  // The smallest body the header allows, element by element. In ASCII
  // every value takes at least a digit and a separator (the last one may
  // end the file without a newline).
  const uint64_t body = file_size - std::min(file_size, h.body_offset);
  uint64_t need = 0;
  for (const auto& e : elements) {
    const auto total =
        MulAdd(e.count, ascii ? 2 * e.tokens : e.min_bytes, need);
    if (!total || *total > body + (ascii ? 1 : 0)) {
      return absl::InvalidArgumentError(StrCat(
          "PLY header declares ", e.count, " ", e.name,
          " elements, which need at least ", total ? StrCat(*total) : "2^64",
          " bytes of ", ascii ? "ASCII" : "binary", " data, but the file has ",
          body, " bytes after the header"));
    }
    need = *total;
  }
  return absl::OkStatus();
}

absl::Status CheckPcdHeader(const std::string& head, uint64_t file_size) {
  const HeaderLines h = SplitHeader(
      head, [](std::string_view l) { return l.starts_with("DATA"); });
  std::vector<std::string_view> fields, sizes, types, counts;
  std::optional<uint64_t> width, height, points;
  std::string_view data;
  for (size_t n = 0; n < h.lines.size(); ++n) {
    const auto w = SplitWhitespace(h.lines[n]);
    if (w.empty() || w[0].starts_with("#")) continue;
    const std::vector<std::string_view> rest(w.begin() + 1, w.end());
    const auto number = [&](std::optional<uint64_t>* out) -> absl::Status {
      *out = rest.size() == 1 ? Count(rest[0]) : std::nullopt;
      if (!*out || **out > kMaxCount) {
        return absl::InvalidArgumentError(
            StrCat("PCD header: ", w[0], " '", h.lines[n].substr(0, 80),
                   "': expected a count from 0 to ", kMaxCount));
      }
      return absl::OkStatus();
    };
    if (w[0] == "FIELDS") {
      fields = rest;
    } else if (w[0] == "SIZE") {
      sizes = rest;
    } else if (w[0] == "TYPE") {
      types = rest;
    } else if (w[0] == "COUNT") {
      counts = rest;
    } else if (w[0] == "WIDTH") {
      RETURN_IF_ERROR(number(&width));
    } else if (w[0] == "HEIGHT") {
      RETURN_IF_ERROR(number(&height));
    } else if (w[0] == "POINTS") {
      RETURN_IF_ERROR(number(&points));
    } else if (w[0] == "DATA") {
      data = rest.empty() ? std::string_view() : rest[0];
    }
  }
  if (!h.ended ||
      (data != "ascii" && data != "binary" && data != "binary_compressed")) {
    return absl::InvalidArgumentError(
        StrCat("PCD header has no valid DATA line (ascii, binary or "
               "binary_compressed) within its first ",
               kMaxHeaderBytes, " bytes"));
  }
  bool has_x = false, has_y = false, has_z = false;
  for (const auto f : fields) {
    has_x |= f == "x";
    has_y |= f == "y";
    has_z |= f == "z";
  }
  if (!(has_x && has_y && has_z))
    return absl::InvalidArgumentError("PCD header lacks x, y and z fields");
  if (sizes.size() != fields.size() || types.size() != fields.size() ||
      (!counts.empty() && counts.size() != fields.size())) {
    return absl::InvalidArgumentError(
        StrCat("PCD header: SIZE, TYPE and COUNT need one entry per field (",
               fields.size(), " FIELDS, ", sizes.size(), " SIZE, ",
               types.size(), " TYPE, ", counts.size(), " COUNT)"));
  }
  uint64_t point_step = 0, tokens = 0;
  for (size_t i = 0; i < fields.size(); ++i) {
    const auto size = Count(sizes[i]);
    if (!size || (*size != 1 && *size != 2 && *size != 4 && *size != 8)) {
      return absl::InvalidArgumentError(
          StrCat("PCD header: SIZE '", sizes[i].substr(0, 32), "' of field ",
                 fields[i].substr(0, 32), ": expected 1, 2, 4 or 8"));
    }
    if (types[i] != "F" && types[i] != "I" && types[i] != "U") {
      return absl::InvalidArgumentError(
          StrCat("PCD header: TYPE '", types[i].substr(0, 32), "' of field ",
                 fields[i].substr(0, 32), ": expected F, I or U"));
    }
    // A field of more than 2^20 values is not a point attribute.
    const auto count =
        counts.empty() ? std::optional<uint64_t>(1) : Count(counts[i]);
    if (!count || *count == 0 || *count > (uint64_t{1} << 20)) {
      return absl::InvalidArgumentError(
          StrCat("PCD header: COUNT '", counts[i].substr(0, 32), "' of field ",
                 fields[i].substr(0, 32), ": expected 1 to 1048576"));
    }
    if (fields[i] == "x" || fields[i] == "y" || fields[i] == "z") {
      // PCL copies x, y, z into PointXYZ only when they are single floats;
      // any other type would silently read as 0.
      if (types[i] != "F" || *size != 4 || *count != 1) {
        return absl::InvalidArgumentError(
            StrCat("PCD field ", fields[i],
                   " must be a single 4-byte float (TYPE F, SIZE 4, COUNT 1)"));
      }
    }
    point_step += *size * *count;
    tokens += *count;
  }
  if (!points || *points == 0)
    return absl::InvalidArgumentError("PCD header declares no points (POINTS)");
  const uint64_t w = width.value_or(*points), ht = height.value_or(1);
  if (w * ht != *points) {  // both below 2^31: no overflow in 64 bits
    return absl::InvalidArgumentError(StrCat(
        "PCD header: WIDTH ", w, " x HEIGHT ", ht, " is not POINTS ", *points));
  }
  const uint64_t body = file_size - std::min(file_size, h.body_offset);
  uint64_t need = 0, have = body;
  const char* unit = "bytes";
  if (data == "binary") {
    need = *points * point_step;  // < 2^31 * 2^23 * 8
  } else if (data == "binary_compressed") {
    need = *points * point_step;
    have = body < 8 ? 0 : (body - 8) * kMaxLzfRatio;
    unit = "bytes once decompressed";
  } else {
    need = *points * tokens * 2;
    have = body + 1;
  }
  if (need > have) {
    return absl::InvalidArgumentError(
        StrCat("PCD header declares ", *points, " points of ", point_step,
               " bytes, which need at least ", need, " ", unit,
               " of data, but the file has ", body, " bytes after the header"));
  }
  return absl::OkStatus();
}

absl::Status CheckHeader(const std::string& path, const std::string& format) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot open ", path));
  std::error_code ec;
  const uint64_t file_size = std::filesystem::file_size(path, ec);
  if (ec)
    return absl::InvalidArgumentError(
        StrCat("cannot determine the size of ", path, ": ", ec.message()));
  std::string head(
      static_cast<size_t>(std::min<uint64_t>(file_size, kMaxHeaderBytes)),
      '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  return format == "ply" ? CheckPlyHeader(head, file_size)
                         : CheckPcdHeader(head, file_size);
}

}  // namespace

absl::StatusOr<geometry::PointCloud> ReadPointCloudFile(
    const std::string& path, const std::string& format) {
  if (format != "ply" && format != "pcd") {
    return absl::InvalidArgumentError(
        StrCat("PCL reads ply or pcd, not '", format, "'"));
  }
  if (absl::Status s = CheckHeader(path, format); !s.ok()) return s;
  pcl::PointCloud<pcl::PointXYZ> pc;
  int rc = -1;
  try {
    if (format == "ply") {
      rc = pcl::io::loadPLYFile(path, pc);
    } else if (format == "pcd") {
      rc = pcl::io::loadPCDFile(path, pc);
    } else {
      return absl::InvalidArgumentError(
          StrCat("PCL reads ply or pcd, not '", format, "'"));
    }
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(
        StrCat("cannot read ", format, " file: ", e.what()));
  }
  if (rc < 0)
    return absl::InvalidArgumentError(
        StrCat("not a readable ", ToUpper(format), " point cloud"));
  geometry::PointCloud out;
  out.Reserve(pc.size());
  for (size_t i = 0; i < pc.size(); ++i) {
    const auto& p = pc[i];
    // NaN is PCL's "no measurement" in organised (depth camera) clouds:
    // such a point is absent and skipped. Infinity is no sensor's output
    // and would make every bounding box infinite.
    if (std::isinf(p.x) || std::isinf(p.y) || std::isinf(p.z)) {
      return absl::InvalidArgumentError(
          StrCat("point ", i, ": non-finite coordinate"));
    }
    if (std::isnan(p.x) || std::isnan(p.y) || std::isnan(p.z)) continue;
    out.Add({p.x, p.y, p.z}, 0);
  }
  if (out.size() == 0)
    return absl::InvalidArgumentError(
        StrCat("the ", ToUpper(format), " file holds no finite point"));
  return out;
}

}  // namespace vantage::pcl_adapter
