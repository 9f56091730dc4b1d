#include "core/io/off_reader.h"

#include <algorithm>
#include <fstream>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/io/line_reader.h"

namespace vantage::io {

namespace {

// The smallest records the format allows: "0 0 0\n" and "3 0 1 2\n". A
// header's counts are checked against the bytes left with these, so an
// 11-byte file declaring 10^9 faces is refused before a reservation.
constexpr uint64_t kMinVertexBytes = 6;
constexpr uint64_t kMinFaceBytes = 8;

// Bytes from the current position to the end, when the stream can seek.
std::optional<uint64_t> BytesLeft(std::istream& in) {
  const std::istream::pos_type here = in.tellg();
  if (here == std::istream::pos_type(-1)) return std::nullopt;
  in.seekg(0, std::ios::end);
  const std::istream::pos_type end = in.tellg();
  in.seekg(here);
  if (end == std::istream::pos_type(-1) || !in || end < here)
    return std::nullopt;
  return static_cast<uint64_t>(end - here);
}

std::string_view StripComment(std::string_view line) {
  const size_t hash = line.find('#');
  return hash == std::string_view::npos ? line : line.substr(0, hash);
}

std::optional<uint64_t> Count(std::string_view w) {
  const auto v = ParseInt(w);
  if (!v || *v < 0) return std::nullopt;
  return static_cast<uint64_t>(*v);
}

}  // namespace

absl::StatusOr<geometry::TriangleMesh> ReadOff(std::istream& in,
                                               const OffOptions& options) {
  // Indices are stored as int, so no cap may exceed INT_MAX.
  constexpr size_t kIntMax =
      static_cast<size_t>(std::numeric_limits<int>::max());
  const size_t max_vertices = std::min(options.max_vertices, kIntMax);
  const size_t max_triangles = std::min(options.max_triangles, kIntMax);
  const std::optional<uint64_t> size = BytesLeft(in);
  LineReader reader(in, 1 << 16);
  const auto where = [&] { return StrCat("OFF line ", reader.line_number()); };
  std::string_view line;
  // The next line with content, comments stripped; empty words at the end.
  std::vector<std::string_view> words;
  const auto next = [&]() -> absl::StatusOr<bool> {
    while (true) {
      ASSIGN_OR_RETURN(const bool more, reader.Next(&line));
      if (!more) return false;
      words = SplitWhitespace(StripComment(line));
      if (!words.empty()) return true;
    }
  };

  ASSIGN_OR_RETURN(bool more, next());
  if (!more) return absl::InvalidArgumentError("OFF file is empty");
  const std::string_view key = words[0];
  // [ST][C][N]OFF: texture coordinates, colours and normals follow x y z
  // on a vertex line and are skipped; 4OFF / nOFF change the dimension.
  if (key.size() < 3 || key.substr(key.size() - 3) != "OFF" ||
      key.find_first_not_of("STCN") < key.size() - 3) {
    return absl::InvalidArgumentError(
        StrCat(where(), ": not an OFF file (header '", key.substr(0, 32),
               "', expected OFF, COFF, NOFF, ...)"));
  }
  std::vector<std::string_view> counts(words.begin() + 1, words.end());
  if (!counts.empty() && counts[0] == "BINARY") {
    return absl::InvalidArgumentError(
        StrCat(where(), ": binary OFF is not supported (write it as ASCII)"));
  }
  if (counts.empty()) {
    ASSIGN_OR_RETURN(more, next());
    if (!more)
      return absl::InvalidArgumentError("OFF file ends before its counts");
    counts = words;
  }
  const std::optional<uint64_t> nv = Count(counts[0]);
  const std::optional<uint64_t> nf =
      counts.size() >= 2 ? Count(counts[1]) : std::nullopt;
  if (!nv || !nf) {
    return absl::InvalidArgumentError(
        StrCat(where(), ": expected the counts 'vertices faces [edges]', got '",
               StripWhitespace(line).substr(0, 80), "'"));
  }
  if (*nv > max_vertices) {
    return absl::ResourceExhaustedError(
        StrCat(where(), ": ", *nv, " vertices, more than ", max_vertices));
  }
  if (*nf > max_triangles) {
    return absl::ResourceExhaustedError(StrCat(
        where(), ": ", *nf, " faces, more than ", max_triangles, " triangles"));
  }
  if (*nf == 0) return absl::InvalidArgumentError("OFF file has no faces");
  // Both counts are below 2^31 here, so the sum cannot overflow.
  const uint64_t need = *nv * kMinVertexBytes + *nf * kMinFaceBytes;
  if (size) {
    const uint64_t left =
        *size -
        std::min<uint64_t>(
            *size, static_cast<uint64_t>(reader.line_offset() +
                                         static_cast<int64_t>(line.size())));
    // The last record may end the file without its newline.
    if (need > left + 1) {
      return absl::InvalidArgumentError(
          StrCat(where(), ": the header declares ", *nv, " vertices and ", *nf,
                 " faces, which need at least ", need, " bytes, but ", left,
                 " follow"));
    }
  }
  geometry::TriangleMesh mesh;
  // Without a size (a pipe) the counts are not trusted for reservations.
  const uint64_t cap = size ? *nv : std::min<uint64_t>(*nv, 1 << 16);
  mesh.vertices.reserve(static_cast<size_t>(cap));
  mesh.triangles.reserve(
      static_cast<size_t>(size ? *nf : std::min<uint64_t>(*nf, 1 << 16)));
  for (uint64_t i = 0; i < *nv; ++i) {
    ASSIGN_OR_RETURN(more, next());
    if (!more) {
      return absl::InvalidArgumentError(
          StrCat("OFF file is truncated: it ends after ", i, " of ", *nv,
                 " vertices"));
    }
    if (words.size() < 3)
      return absl::InvalidArgumentError(
          StrCat(where(), ": vertex needs x y z"));
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
      const auto v = ParseFiniteDouble(words[static_cast<size_t>(k)]);
      if (!v) {
        return absl::InvalidArgumentError(
            StrCat(where(), ": '", words[static_cast<size_t>(k)].substr(0, 40),
                   "' is not a finite number"));
      }
      p[k] = *v;
    }
    mesh.vertices.push_back(p);
  }
  std::vector<int> face;
  for (uint64_t i = 0; i < *nf; ++i) {
    ASSIGN_OR_RETURN(more, next());
    if (!more) {
      return absl::InvalidArgumentError(StrCat(
          "OFF file is truncated: it ends after ", i, " of ", *nf, " faces"));
    }
    const std::optional<uint64_t> n = Count(words[0]);
    if (!n || *n < 3 || *n + 1 > words.size()) {
      return absl::InvalidArgumentError(
          StrCat(where(),
                 ": a face needs 'n i0 ... i(n-1)' with n >= 3 and n "
                 "indices, got '",
                 StripWhitespace(line).substr(0, 80), "'"));
    }
    face.clear();
    for (uint64_t k = 1; k <= *n; ++k) {
      const auto v = ParseInt(words[k]);
      if (!v || *v < 0 || static_cast<uint64_t>(*v) >= *nv) {
        return absl::InvalidArgumentError(
            StrCat(where(), ": vertex index '", words[k].substr(0, 40),
                   "' out of range (", *nv, " vertices)"));
      }
      face.push_back(static_cast<int>(*v));
    }
    if (mesh.triangles.size() + (face.size() - 2) > max_triangles) {
      return absl::ResourceExhaustedError(
          StrCat(where(), ": more than ", max_triangles, " triangles"));
    }
    for (size_t k = 1; k + 1 < face.size(); ++k)
      mesh.triangles.emplace_back(face[0], face[k], face[k + 1]);
  }
  return mesh;
}

absl::StatusOr<geometry::TriangleMesh> ReadOffFile(const std::string& path,
                                                   const OffOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot open ", path));
  return ReadOff(in, options);
}

}  // namespace vantage::io
