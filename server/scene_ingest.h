#pragma once

#include <string>

#include "absl/status/statusor.h"
#include "storage/store.h"
#include "vantage/v1/scene.pb.h"

namespace vantage::server {

struct IngestResult {
  std::string format;  // resolved (inferred when none was given)
  v1::SceneStats stats;
  // The CRS the file itself states, as a PROJ definition: a LAS file's
  // WKT VLR text, else "EPSG:<code>" from its GeoTIFF keys; a CityJSON
  // `referenceSystem` as "EPSG:<code>"; a mission-format waypoint file
  // (qgc-plan, mavlink-wpl, dji-wpml, litchi-csv) its WGS84 CRS
  // (io::WaypointFile::crs). Empty when the file states none (PLY, PCD,
  // OBJ, vantage CSV/GeoJSON waypoints, camera poses, and files without a
  // CRS record).
  std::string file_crs;
};

// The format of the payload at `path` from the file name's extension, then
// from its first bytes; InvalidArgument if neither tells.
absl::StatusOr<std::string> InferFormat(storage::SceneKind kind,
                                        const std::string& name,
                                        const std::string& path);

// Checks that `format` suits `kind`, infers it if empty, and parses the
// payload at `path` with the core readers. Returns InvalidArgument with the
// parser's message (what and where) when the payload does not parse.
// `name` is the file name (or scene name) used to infer the format.
absl::StatusOr<IngestResult> IngestScene(storage::SceneKind kind,
                                         std::string format,
                                         const std::string& name,
                                         const std::string& path);

// The most the declared and the file's CRS may disagree on the file's bbox
// corners (metres on the ground) and still be the same CRS (issue 7: an
// ESRI WKT of an EPSG projection lands within millimetres).
inline constexpr double kCrsAgreementM = 1.0;

// Whether `declared` (the upload's metadata.crs, already validated) is
// the CRS the file states, decided by behaviour: the four horizontal
// corners of the file's bbox are read in both CRSs and compared on the
// ground (geo::MaxHorizontalDisagreementM); more than kCrsAgreementM apart
// is a contradiction, InvalidArgument naming both with reason
// CRS_CONTRADICTS_FILE. Accepted without comparison: a file that states no
// CRS, one whose CRS PROJ cannot read (a bare or garbled WKT), an empty
// bbox, and a LOCAL declaration (the client chooses not to georeference).
absl::Status CheckDeclaredCrs(const std::string& declared,
                              const IngestResult& ingest);

}  // namespace vantage::server
