#include "core/pcl_adapter/pcl_io.h"

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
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
    } else if (w[0] != "VERSION" && w[0] != "VIEWPOINT") {
      // PCL's reader stops reading the header at a line it does not know
      // and then fills a cloud of WIDTH x HEIGHT points from none: an
      // out-of-bounds write (found by fuzz_pcd, docs/fuzzing.md). The PCD
      // header has exactly these entries (PCL, "The PCD file format").
      return absl::InvalidArgumentError(
          StrCat("PCD header: unknown entry '", h.lines[n].substr(0, 80), "'"));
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

namespace {

// The PLY mesh reader (see ReadMeshFile in the header for why it is not
// PCL's). Types as in the PLY spec (Turk 1994) plus the sized aliases.
enum class PlyScalar { kNone, kI8, kU8, kI16, kU16, kI32, kU32, kF32, kF64 };

PlyScalar ParsePlyScalar(std::string_view t) {
  if (t == "char" || t == "int8") return PlyScalar::kI8;
  if (t == "uchar" || t == "uint8") return PlyScalar::kU8;
  if (t == "short" || t == "int16") return PlyScalar::kI16;
  if (t == "ushort" || t == "uint16") return PlyScalar::kU16;
  if (t == "int" || t == "int32") return PlyScalar::kI32;
  if (t == "uint" || t == "uint32") return PlyScalar::kU32;
  if (t == "float" || t == "float32") return PlyScalar::kF32;
  if (t == "double" || t == "float64") return PlyScalar::kF64;
  return PlyScalar::kNone;
}

size_t ScalarBytes(PlyScalar t) {
  switch (t) {
    case PlyScalar::kI8:
    case PlyScalar::kU8:
      return 1;
    case PlyScalar::kI16:
    case PlyScalar::kU16:
      return 2;
    case PlyScalar::kI32:
    case PlyScalar::kU32:
    case PlyScalar::kF32:
      return 4;
    case PlyScalar::kF64:
      return 8;
    case PlyScalar::kNone:
      break;
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  PlyScalar type = PlyScalar::kNone;        // scalar, or a list's items
  PlyScalar count_type = PlyScalar::kNone;  // kNone: not a list
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

// Reads values from a PLY body: binary (either byte order) or ASCII
// whitespace-separated words. Every read is bounded by the body.
class PlyBody {
 public:
  PlyBody(std::string_view body, bool ascii, bool big_endian)
      : body_(body), ascii_(ascii), big_endian_(big_endian) {}

  // Next value of type `t` as a double; false at the end of the data or
  // for a word that is not a number.
  bool Read(PlyScalar t, double* out) {
    if (ascii_) {
      while (pos_ < body_.size() && IsSpace(body_[pos_])) ++pos_;
      const size_t start = pos_;
      while (pos_ < body_.size() && !IsSpace(body_[pos_])) ++pos_;
      if (start == pos_) return false;
      const auto v = ParseDouble(body_.substr(start, pos_ - start));
      if (!v) return false;
      *out = *v;
      return true;
    }
    const size_t n = ScalarBytes(t);
    if (body_.size() - pos_ < n) return false;
    unsigned char b[8];
    std::memcpy(b, body_.data() + pos_, n);
    pos_ += n;
    if (big_endian_ != (std::endian::native == std::endian::big))
      std::reverse(b, b + n);
    switch (t) {
      case PlyScalar::kI8:
        *out = static_cast<int8_t>(b[0]);
        return true;
      case PlyScalar::kU8:
        *out = b[0];
        return true;
      case PlyScalar::kI16:
        *out = Load<int16_t>(b);
        return true;
      case PlyScalar::kU16:
        *out = Load<uint16_t>(b);
        return true;
      case PlyScalar::kI32:
        *out = Load<int32_t>(b);
        return true;
      case PlyScalar::kU32:
        *out = Load<uint32_t>(b);
        return true;
      case PlyScalar::kF32:
        *out = Load<float>(b);
        return true;
      case PlyScalar::kF64:
        *out = Load<double>(b);
        return true;
      case PlyScalar::kNone:
        break;
    }
    return false;
  }
  // Values of type `t` the rest of the body can hold at most (ASCII: one
  // digit and a separator each).
  uint64_t Capacity(PlyScalar t) const {
    const uint64_t left = body_.size() - pos_;
    return ascii_ ? left / 2 + 1 : left / ScalarBytes(t);
  }

 private:
  static bool IsSpace(char c) {
    return c == ' ' || c == '\n' || c == '\r' || c == '\t';
  }
  static std::optional<double> ParseDouble(std::string_view w) {
    // NaN and infinities are words too: the caller decides.
    if (w == "nan" || w == "-nan" || w == "NaN")
      return std::numeric_limits<double>::quiet_NaN();
    if (w == "inf" || w == "-inf")
      return w[0] == '-' ? -std::numeric_limits<double>::infinity()
                         : std::numeric_limits<double>::infinity();
    return ParseFiniteDouble(w);
  }
  template <typename T>
  static T Load(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }

  std::string_view body_;
  bool ascii_;
  bool big_endian_;
  size_t pos_ = 0;
};

absl::StatusOr<geometry::TriangleMesh> ParsePlyMesh(const std::string& file) {
  if (!file.starts_with("ply\n") && !file.starts_with("ply\r\n")) {
    return absl::InvalidArgumentError(
        "not a PLY file (first line must be 'ply')");
  }
  // `h` views into `head`, which must outlive it.
  const std::string head =
      file.substr(0, std::min<size_t>(file.size(), kMaxHeaderBytes));
  const HeaderLines h =
      SplitHeader(head, [](std::string_view l) { return l == "end_header"; });
  if (!h.ended) {
    return absl::InvalidArgumentError(
        StrCat("PLY header has no end_header line within its first ",
               kMaxHeaderBytes, " bytes"));
  }
  std::vector<PlyElement> elements;
  std::string_view format;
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
                           w[1] != "binary_big_endian"))
        return bad("unknown format");
      format = w[1];
    } else if (w[0] == "element") {
      const auto c = w.size() == 3 ? Count(w[2]) : std::nullopt;
      if (!c) return bad("expected 'element <name> <non-negative count>'");
      elements.push_back({std::string(w[1].substr(0, 64)), *c, {}});
    } else if (w[0] == "property") {
      if (elements.empty()) return bad("property before any element");
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        p.count_type = ParsePlyScalar(w[2]);
        p.type = ParsePlyScalar(w[3]);
        p.name = std::string(w[4].substr(0, 64));
        if (p.count_type == PlyScalar::kNone || p.type == PlyScalar::kNone ||
            p.count_type == PlyScalar::kF32 || p.count_type == PlyScalar::kF64)
          return bad("bad list types");
      } else if (w.size() == 3) {
        p.type = ParsePlyScalar(w[1]);
        p.name = std::string(w[2].substr(0, 64));
        if (p.type == PlyScalar::kNone) return bad("unknown property type");
      } else {
        return bad("expected 'property <type> <name>' or 'property list ...'");
      }
      elements.back().properties.push_back(std::move(p));
    } else {
      return bad("unknown header line");
    }
  }
  if (format.empty())
    return absl::InvalidArgumentError("PLY header has no format line");
  const bool ascii = format == "ascii";
  // The vertex element's x, y, z and the face element's index list.
  int64_t vertex_element = -1, face_element = -1;
  std::array<int, 3> xyz = {-1, -1, -1};
  int index_list = -1;
  for (size_t e = 0; e < elements.size(); ++e) {
    const auto& props = elements[e].properties;
    if (elements[e].name == "vertex" && vertex_element < 0) {
      vertex_element = static_cast<int64_t>(e);
      for (size_t k = 0; k < props.size(); ++k) {
        if (props[k].count_type != PlyScalar::kNone) continue;
        const int axis = props[k].name == "x"   ? 0
                         : props[k].name == "y" ? 1
                         : props[k].name == "z" ? 2
                                                : -1;
        if (axis >= 0) xyz[static_cast<size_t>(axis)] = static_cast<int>(k);
      }
    } else if (elements[e].name == "face" && face_element < 0) {
      face_element = static_cast<int64_t>(e);
      for (size_t k = 0; k < props.size(); ++k) {
        if (props[k].count_type != PlyScalar::kNone &&
            (props[k].name == "vertex_indices" ||
             props[k].name == "vertex_index")) {
          index_list = static_cast<int>(k);
          break;
        }
      }
    }
  }
  if (vertex_element < 0 || xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)
    return absl::InvalidArgumentError(
        "PLY file has no vertex element with x, y and z");
  if (face_element < 0 || index_list < 0)
    return absl::InvalidArgumentError(
        "PLY file has no face element with a vertex_indices list (a point "
        "cloud is a POINT_CLOUD scene, not a mesh)");
  const uint64_t nv = elements[static_cast<size_t>(vertex_element)].count;
  const uint64_t nf = elements[static_cast<size_t>(face_element)].count;
  // Indices are ints in geometry::TriangleMesh.
  if (nv > kMaxCount || nf > kMaxCount) {
    return absl::InvalidArgumentError(
        StrCat("PLY header declares ", nv, " vertices and ", nf,
               " faces; at most ", kMaxCount, " of each are supported"));
  }
  if (nf == 0) return absl::InvalidArgumentError("PLY file has no faces");
  // The smallest body the header allows (every list empty), before any
  // reservation.
  const uint64_t body_bytes = file.size() - h.body_offset;
  uint64_t need = 0;
  for (const auto& e : elements) {
    uint64_t per = 0;
    for (const auto& p : e.properties)
      per += ascii ? 2
                   : ScalarBytes(p.count_type != PlyScalar::kNone ? p.count_type
                                                                  : p.type);
    const auto total = MulAdd(e.count, per, need);
    if (!total || *total > body_bytes + (ascii ? 1 : 0)) {
      return absl::InvalidArgumentError(StrCat(
          "PLY header declares ", e.count, " ", e.name,
          " elements, which need at least ", total ? StrCat(*total) : "2^64",
          " bytes of ", ascii ? "ASCII" : "binary", " data, but the file has ",
          body_bytes, " bytes after the header"));
    }
    need = *total;
  }
  PlyBody body(std::string_view(file).substr(h.body_offset), ascii,
               format == "binary_big_endian");
  geometry::TriangleMesh mesh;
  mesh.vertices.reserve(static_cast<size_t>(nv));
  mesh.triangles.reserve(static_cast<size_t>(nf));
  std::vector<int> face;
  for (size_t e = 0; e < elements.size(); ++e) {
    const PlyElement& el = elements[e];
    const bool is_vertex = static_cast<int64_t>(e) == vertex_element;
    const bool is_face = static_cast<int64_t>(e) == face_element;
    for (uint64_t i = 0; i < el.count; ++i) {
      const auto truncated = [&] {
        return absl::InvalidArgumentError(
            StrCat("PLY data ends (or holds a non-number) in ", el.name, " ", i,
                   " of ", el.count));
      };
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      for (size_t k = 0; k < el.properties.size(); ++k) {
        const PlyProperty& prop = el.properties[k];
        double v = 0;
        if (prop.count_type == PlyScalar::kNone) {
          if (!body.Read(prop.type, &v)) return truncated();
          if (is_vertex) {
            for (int a = 0; a < 3; ++a) {
              if (xyz[static_cast<size_t>(a)] == static_cast<int>(k)) p[a] = v;
            }
          }
          continue;
        }
        double count = 0;
        if (!body.Read(prop.count_type, &count)) return truncated();
        // A list count is bounded by the bytes left, so a hostile count
        // ends in "truncated", not in a loop over 2^32 items.
        if (!(count >= 0) || count != std::floor(count) ||
            count > static_cast<double>(body.Capacity(prop.type))) {
          return absl::InvalidArgumentError(
              StrCat("PLY ", el.name, " ", i, ": list ", prop.name, " of ",
                     count, " items, more than the data holds"));
        }
        const bool indices = is_face && static_cast<int>(k) == index_list;
        if (indices) face.clear();
        for (uint64_t j = 0; j < static_cast<uint64_t>(count); ++j) {
          if (!body.Read(prop.type, &v)) return truncated();
          if (!indices) continue;
          if (!(v >= 0) || v >= static_cast<double>(nv) || v != std::floor(v)) {
            return absl::InvalidArgumentError(
                StrCat("PLY face ", i, ": vertex index ", v, " out of range (",
                       nv, " vertices)"));
          }
          face.push_back(static_cast<int>(v));
        }
        if (indices) {
          if (face.size() < 3) {
            return absl::InvalidArgumentError(StrCat(
                "PLY face ", i, " has ", face.size(), " vertices (needs 3)"));
          }
          if (mesh.triangles.size() + face.size() - 2 > kMaxCount) {
            return absl::InvalidArgumentError(StrCat(
                "PLY faces fan into more than ", kMaxCount, " triangles"));
          }
          for (size_t a = 1; a + 1 < face.size(); ++a)
            mesh.triangles.emplace_back(face[0], face[a], face[a + 1]);
        }
      }
      if (is_vertex) {
        if (!p.allFinite()) {
          return absl::InvalidArgumentError(
              StrCat("PLY vertex ", i, ": non-finite coordinate"));
        }
        mesh.vertices.push_back(p);
      }
    }
  }
  return mesh;
}

}  // namespace

absl::StatusOr<geometry::TriangleMesh> ReadMeshFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot open ", path));
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) {
    return absl::InvalidArgumentError(
        StrCat("cannot determine the size of ", path, ": ", ec.message()));
  }
  std::string file(static_cast<size_t>(size), '\0');
  in.read(file.data(), static_cast<std::streamsize>(file.size()));
  file.resize(static_cast<size_t>(in.gcount()));
  return ParsePlyMesh(file);
}

}  // namespace vantage::pcl_adapter
