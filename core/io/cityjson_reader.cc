#include "core/io/cityjson_reader.h"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <string_view>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/io/json_dom.h"

namespace vantage::io {

namespace {

using internal::Expect;
using internal::Json;

struct Transform {
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  Eigen::Vector3d translate = Eigen::Vector3d::Zero();
};

// Object keys are client-chosen and may be megabytes long; error messages
// quote at most 64 bytes of them.
std::string Key(std::string_view key) {
  if (key.size() <= 64) return std::string(key);
  return StrCat(key.substr(0, 64), "...");
}

// `where` is the JSON path prefix of `doc`: "" or "line 1.".
absl::StatusOr<Transform> ReadTransform(const Json& doc,
                                        const std::string& where) {
  Transform t;
  if (!doc.contains("transform")) return t;
  const Json& tr = doc["transform"];
  const std::string tw = where + "transform";
  RETURN_IF_ERROR(
      Expect(tr.is_object(), tw, "an object with scale[3] and translate[3]"));
  for (const char* name : {"scale", "translate"}) {
    const std::string w = StrCat(tw, ".", name);
    RETURN_IF_ERROR(Expect(tr.contains(name), w, "an array of 3 numbers"));
    const Json& a = tr[name];
    RETURN_IF_ERROR(
        Expect(a.is_array() && a.size() == 3, w, "an array of 3 numbers"));
    const bool scale = std::string_view(name) == "scale";
    for (size_t i = 0; i < 3; ++i) {
      const std::string iw = StrCat(w, "[", i, "]");
      RETURN_IF_ERROR(Expect(a[i].is_number(), iw, "a number"));
      const double v = a[i].get<double>();
      // A zero scale collapses every vertex onto one plane.
      RETURN_IF_ERROR(Expect(!scale || v != 0, iw, "a non-zero number"));
      (scale ? t.scale : t.translate)[static_cast<int>(i)] = v;
    }
  }
  return t;
}

// Applies the transform to the raw vertices the parser diverted, in place.
absl::Status DecodeVertices(bool seen, const Transform& t,
                            const std::string& where,
                            std::vector<Eigen::Vector3d>* vertices) {
  if (!seen)
    return absl::InvalidArgumentError(
        StrCat(where, "vertices: no \"vertices\" array"));
  for (size_t i = 0; i < vertices->size(); ++i) {
    Eigen::Vector3d& p = (*vertices)[i];
    p = p.cwiseProduct(t.scale) + t.translate;
    if (!p.allFinite()) {
      return absl::InvalidArgumentError(
          StrCat(where, "vertices[", i,
                 "]: non-finite coordinate after the transform"));
    }
  }
  return absl::OkStatus();
}

SurfaceType TypeFromName(const std::string& s) {
  if (s == "RoofSurface") return SurfaceType::kRoof;
  if (s == "WallSurface") return SurfaceType::kWall;
  if (s == "GroundSurface") return SurfaceType::kGround;
  return SurfaceType::kOther;
}

double LodValue(const Json& lod) {
  if (lod.is_number()) return lod.get<double>();
  if (lod.is_string()) {
    const auto v = ParseFiniteDouble(lod.get<std::string>());
    return v ? *v : -1;
  }
  return -1;
}

std::string LodString(const Json& lod) {
  if (lod.is_string()) return lod.get<std::string>();
  if (lod.is_number_unsigned()) return std::to_string(lod.get<uint64_t>());
  if (lod.is_number_integer()) return std::to_string(lod.get<int64_t>());
  if (lod.is_number()) return fmt::format("{}", lod.get<double>());
  return "";
}

// A vertex or semantic-surface index: a non-negative integer below `size`.
// nlohmann stores integers above INT64_MAX as unsigned, so both are read.
absl::StatusOr<size_t> Index(const Json& v, size_t size,
                             const std::string& where, const char* what,
                             const char* of) {
  if (!v.is_number_integer())
    return absl::InvalidArgumentError(StrCat(where, ": expected a ", what));
  const bool ok = v.is_number_unsigned()
                      ? v.get<uint64_t>() < size
                      : v.get<int64_t>() >= 0 &&
                            static_cast<uint64_t>(v.get<int64_t>()) < size;
  if (!ok) {
    return absl::InvalidArgumentError(StrCat(where, ": ", what, " ", v.dump(),
                                             " out of range (", size, " ", of,
                                             ")"));
  }
  return v.is_number_unsigned() ? static_cast<size_t>(v.get<uint64_t>())
                                : static_cast<size_t>(v.get<int64_t>());
}

struct Builder {
  const std::vector<Eigen::Vector3d>& vertices;
  const std::vector<SurfaceType>& surfaces;  // semantics.surfaces[k].type
  CityBuilding* b;

  // A surface: [ring, ring, ...], ring = [index, ...]; `value` is its
  // semantics.values entry (an index into `surfaces`, null or absent).
  absl::Status Surface(const Json& s, const Json* value,
                       const std::string& where, const std::string& vwhere) {
    RETURN_IF_ERROR(Expect(s.is_array() && !s.empty(), where,
                           "a non-empty array of rings"));
    CityFace face;
    for (size_t r = 0; r < s.size(); ++r) {
      const Json& ring = s[r];
      const std::string rw = StrCat(where, "[", r, "]");
      RETURN_IF_ERROR(Expect(ring.is_array(), rw, "an array"));
      std::vector<Eigen::Vector3d> pts;
      pts.reserve(ring.size());
      for (size_t k = 0; k < ring.size(); ++k) {
        ASSIGN_OR_RETURN(const size_t idx, Index(ring[k], vertices.size(),
                                                 StrCat(rw, "[", k, "]"),
                                                 "vertex index", "vertices"));
        pts.push_back(vertices[idx]);
      }
      if (pts.size() >= 3) {
        face.polygon.push_back(std::move(pts));
      } else if (r == 0) {
        return absl::OkStatus();  // degenerate outer ring: skip the face
      }
    }
    if (face.polygon.empty()) return absl::OkStatus();
    if (value != nullptr && !value->is_null()) {
      ASSIGN_OR_RETURN(const size_t k, Index(*value, surfaces.size(), vwhere,
                                             "surface index", "surfaces"));
      face.type = surfaces[k];
      face.semantic = true;
    }
    b->faces.push_back(std::move(face));
    return absl::OkStatus();
  }

  // depth: 1 = MultiSurface (surfaces), 2 = Solid (shells), 3 = MultiSolid.
  // `values` mirrors `boundaries` one level shallower (CityJSON 2.0 §
  // "Semantics of geometric primitives"); null or absent means none.
  absl::Status Walk(const Json& boundaries, const Json* values, int depth,
                    const std::string& where, const std::string& vwhere) {
    RETURN_IF_ERROR(Expect(boundaries.is_array(), where, "an array"));
    if (values != nullptr && values->is_null()) values = nullptr;
    if (values != nullptr)
      RETURN_IF_ERROR(Expect(values->is_array(), vwhere, "an array"));
    for (size_t i = 0; i < boundaries.size(); ++i) {
      const Json* v =
          values != nullptr && i < values->size() ? &(*values)[i] : nullptr;
      const std::string w = StrCat(where, "[", i, "]");
      const std::string vw = StrCat(vwhere, "[", i, "]");
      if (depth == 1) {
        RETURN_IF_ERROR(Surface(boundaries[i], v, w, vw));
      } else {
        RETURN_IF_ERROR(Walk(boundaries[i], v, depth - 1, w, vw));
      }
    }
    return absl::OkStatus();
  }
};

// Infers roof / wall / ground from orientation for faces without semantics:
// near-vertical -> wall; facing down or lying at the bottom -> ground;
// everything else facing up -> roof.
void InferTypes(CityBuilding* b) {
  double zmin = std::numeric_limits<double>::infinity();
  for (const auto& f : b->faces) {
    for (const auto& p : f.polygon[0]) zmin = std::min(zmin, p.z());
  }
  for (auto& f : b->faces) {
    if (f.semantic) continue;
    const Eigen::Vector3d n = geometry::NewellNormal(f.polygon[0]);
    const double len = n.norm();
    if (len == 0) continue;
    const double nz = n.z() / len;
    double zmax = -std::numeric_limits<double>::infinity();
    for (const auto& p : f.polygon[0]) zmax = std::max(zmax, p.z());
    if (std::abs(nz) < 0.17) {  // within ~10 deg of vertical
      f.type = SurfaceType::kWall;
    } else if (nz < 0 || zmax - zmin < 0.05) {
      f.type = SurfaceType::kGround;
    } else {
      f.type = SurfaceType::kRoof;
    }
  }
}

absl::Status Triangulate(CityBuilding* b, const std::string& where) {
  for (size_t fi = 0; fi < b->faces.size(); ++fi) {
    const auto& poly = b->faces[fi].polygon;
    auto tris = geometry::TriangulatePolygon(poly);
    if (!tris.ok())
      return absl::InvalidArgumentError(
          StrCat(where, " face ", fi, ": ", tris.status().message()));
    const int base = static_cast<int>(b->mesh.vertices.size());
    for (const auto& ring : poly) {
      for (const auto& p : ring) {
        b->mesh.vertices.push_back(p);
        b->bbox.Extend(p);
      }
    }
    for (const auto& t : *tris) {
      b->mesh.triangles.emplace_back(t + Eigen::Vector3i::Constant(base));
      b->face_of_triangle.push_back(static_cast<int>(fi));
    }
  }
  return absl::OkStatus();
}

// The semantic surface types of geometry `g` (at path `gw`); `values` is
// set to its semantics.values, if any.
absl::StatusOr<std::vector<SurfaceType>> ReadSemantics(const Json& g,
                                                       const std::string& gw,
                                                       const Json** values) {
  std::vector<SurfaceType> out;
  *values = nullptr;
  if (!g.contains("semantics") || g["semantics"].is_null()) return out;
  const Json& sem = g["semantics"];
  const std::string sw = gw + ".semantics";
  RETURN_IF_ERROR(Expect(sem.is_object(), sw, "an object"));
  if (sem.contains("surfaces")) {
    const Json& surfaces = sem["surfaces"];
    RETURN_IF_ERROR(Expect(surfaces.is_array(), sw + ".surfaces", "an array"));
    for (size_t k = 0; k < surfaces.size(); ++k) {
      const Json& st = surfaces[k];
      const std::string kw = StrCat(sw, ".surfaces[", k, "]");
      RETURN_IF_ERROR(Expect(st.is_object(), kw, "an object"));
      RETURN_IF_ERROR(Expect(st.contains("type") && st["type"].is_string(),
                             kw + ".type", "a string"));
      out.push_back(TypeFromName(st["type"].get<std::string>()));
    }
  }
  if (sem.contains("values")) *values = &sem["values"];
  return out;
}

absl::Status ReadObjects(const Json& objects,
                         const std::vector<Eigen::Vector3d>& vertices,
                         const CityJsonOptions& options,
                         const std::string& where, CityModel* model) {
  RETURN_IF_ERROR(Expect(objects.is_object(), where, "an object"));
  const double wanted =
      options.lod == "highest" ? -1 : LodValue(Json(options.lod));
  for (auto it = objects.begin(); it != objects.end(); ++it) {
    const Json& obj = it.value();
    const std::string ow = StrCat(where, ".", Key(it.key()));
    RETURN_IF_ERROR(Expect(obj.is_object(), ow, "an object"));
    if (!obj.contains("type"))
      return absl::InvalidArgumentError(
          StrCat(ow, ": CityObject without a type"));
    RETURN_IF_ERROR(Expect(obj["type"].is_string(), ow + ".type", "a string"));
    const std::string type = obj["type"].get<std::string>();
    ++model->object_counts[type];
    if (type != "Building" && type != "BuildingPart") continue;
    std::string parent_id;
    if (obj.contains("parents")) {
      const Json& parents = obj["parents"];
      RETURN_IF_ERROR(
          Expect(parents.is_array(), ow + ".parents", "an array of strings"));
      for (size_t i = 0; i < parents.size(); ++i) {
        RETURN_IF_ERROR(Expect(parents[i].is_string(),
                               StrCat(ow, ".parents[", i, "]"), "a string"));
      }
      if (!parents.empty()) parent_id = parents[0].get<std::string>();
    }
    if (!obj.contains("geometry")) continue;
    const Json& geometry = obj["geometry"];
    RETURN_IF_ERROR(Expect(geometry.is_array(), ow + ".geometry", "an array"));
    // Pick the geometry: the requested LoD, else the highest.
    size_t chosen = geometry.size();
    double chosen_lod = -2;
    for (size_t i = 0; i < geometry.size(); ++i) {
      const Json& g = geometry[i];
      const std::string gw = StrCat(ow, ".geometry[", i, "]");
      RETURN_IF_ERROR(Expect(g.is_object(), gw, "an object"));
      if (!g.contains("type"))
        return absl::InvalidArgumentError(
            StrCat(gw, ": geometry without a type"));
      RETURN_IF_ERROR(Expect(g["type"].is_string(), gw + ".type", "a string"));
      if (g.contains("lod")) {
        RETURN_IF_ERROR(Expect(g["lod"].is_number() || g["lod"].is_string(),
                               gw + ".lod", "a number or a string"));
      }
      const std::string gt = g["type"].get<std::string>();
      if (gt == "GeometryInstance" || gt == "MultiPoint" ||
          gt == "MultiLineString")
        continue;
      const double lod = g.contains("lod") ? LodValue(g["lod"]) : 0;
      if (wanted >= 0 && std::abs(lod - wanted) < 1e-9) {
        chosen = i;
        break;
      }
      if (lod > chosen_lod) {
        chosen = i;
        chosen_lod = lod;
      }
    }
    if (chosen == geometry.size()) continue;
    const Json& g = geometry[chosen];
    const std::string gw = StrCat(ow, ".geometry[", chosen, "]");
    const std::string gt = g["type"].get<std::string>();
    int depth = 0;
    if (gt == "MultiSurface" || gt == "CompositeSurface") {
      depth = 1;
    } else if (gt == "Solid") {
      depth = 2;
    } else if (gt == "MultiSolid" || gt == "CompositeSolid") {
      depth = 3;
    } else {
      return absl::InvalidArgumentError(
          StrCat(gw, ": unsupported geometry type ", Key(gt)));
    }
    if (!g.contains("boundaries"))
      return absl::InvalidArgumentError(
          StrCat(gw, ": geometry without boundaries"));
    CityBuilding b;
    b.id = it.key();
    b.parent_id = parent_id;
    b.type = type;
    b.geometry_type = gt;
    b.lod = g.contains("lod") ? LodString(g["lod"]) : "";
    const Json* values = nullptr;
    ASSIGN_OR_RETURN(const std::vector<SurfaceType> surfaces,
                     ReadSemantics(g, gw, &values));
    Builder builder{vertices, surfaces, &b};
    RETURN_IF_ERROR(builder.Walk(g["boundaries"], values, depth,
                                 gw + ".boundaries", gw + ".semantics.values"));
    if (b.faces.empty()) continue;
    InferTypes(&b);
    RETURN_IF_ERROR(Triangulate(&b, ow));
    model->bbox.Extend(b.bbox.min);
    model->bbox.Extend(b.bbox.max);
    model->buildings.push_back(std::move(b));
  }
  return absl::OkStatus();
}

absl::Status CheckHeader(const Json& doc, const std::string& where,
                         CityModel* model) {
  if (!doc.is_object() || !doc.contains("type") || !doc["type"].is_string() ||
      doc["type"].get<std::string>() != "CityJSON") {
    return absl::InvalidArgumentError(StrCat(
        where,
        "not a CityJSON document (top-level \"type\" must be \"CityJSON\")"));
  }
  if (doc.contains("version")) {
    RETURN_IF_ERROR(
        Expect(doc["version"].is_string(), where + "version", "a string"));
    model->version = doc["version"].get<std::string>();
  }
  const std::string mm = model->version.substr(0, 3);  // "1.0.3" -> "1.0"
  if (mm != "1.0" && mm != "1.1" && mm != "2.0") {
    return absl::InvalidArgumentError(StrCat("unsupported CityJSON version '",
                                             Key(model->version),
                                             "' (supported: 1.0, 1.1, 2.0)"));
  }
  if (doc.contains("metadata")) {
    const Json& md = doc["metadata"];
    const std::string mw = where + "metadata";
    RETURN_IF_ERROR(Expect(md.is_object(), mw, "an object"));
    // 1.0 used "crs": {"epsg": N}; 1.1+ "referenceSystem".
    if (md.contains("referenceSystem")) {
      RETURN_IF_ERROR(Expect(md["referenceSystem"].is_string(),
                             mw + ".referenceSystem", "a string"));
      model->crs =
          CrsFromReferenceSystem(md["referenceSystem"].get<std::string>());
    } else if (md.contains("crs")) {
      const Json& crs = md["crs"];
      RETURN_IF_ERROR(Expect(crs.is_object(), mw + ".crs", "an object"));
      if (crs.contains("epsg")) {
        const Json& e = crs["epsg"];
        // EPSG codes are positive and below 2^31 (PROJ stores them as int);
        // nlohmann keeps every non-negative integer as unsigned.
        const bool code =
            e.is_number_unsigned() && e.get<uint64_t>() >= 1 &&
            e.get<uint64_t>() <= std::numeric_limits<int32_t>::max();
        RETURN_IF_ERROR(Expect(code, mw + ".crs.epsg",
                               "an EPSG code (a positive integer)"));
        model->crs = StrCat("EPSG:", e.get<uint64_t>());
      }
    }
  }
  return absl::OkStatus();
}

// Reads the rest of `in`, refusing more than `max_bytes` (before reading
// anything when the stream can tell its size).
absl::StatusOr<std::string> ReadAll(std::istream& in, size_t max_bytes) {
  const auto too_big = [max_bytes] {
    return absl::ResourceExhaustedError(StrCat(
        "CityJSON document larger than max_document_bytes (", max_bytes,
        " bytes); raise CityJsonOptions::max_document_bytes to read it"));
  };
  std::string text;
  const std::streampos start = in.tellg();
  if (start != std::streampos(-1) && in.seekg(0, std::ios::end)) {
    const std::streamoff size = in.tellg() - start;
    in.seekg(start);
    if (size > 0 && static_cast<uint64_t>(size) > max_bytes) return too_big();
    if (size > 0) text.reserve(static_cast<size_t>(size));
  }
  in.clear();
  char block[1 << 16];
  while (in.read(block, sizeof(block)) || in.gcount() > 0) {
    text.append(block, static_cast<size_t>(in.gcount()));
    if (text.size() > max_bytes) return too_big();
  }
  return text;
}

absl::StatusOr<CityModel> ReadCityJsonUnguarded(
    std::istream& in, const CityJsonOptions& options) {
  ASSIGN_OR_RETURN(const std::string text,
                   ReadAll(in, options.max_document_bytes));
  if (StripWhitespace(text).empty())
    return absl::InvalidArgumentError("empty CityJSON document");
  CityModel model;
  // CityJSONSeq: several JSON documents, one per line.
  const size_t first_nl = text.find('\n');
  const bool seq =
      first_nl != std::string::npos &&
      text.find("\"CityJSONFeature\"", first_nl) != std::string::npos;
  std::vector<Eigen::Vector3d> vertices;
  bool vertices_seen = false;
  internal::JsonParseOptions po;
  po.vertices = &vertices;
  po.vertices_seen = &vertices_seen;
  if (!seq) {
    ASSIGN_OR_RETURN(const Json doc, internal::ParseJson(text, "document", po));
    RETURN_IF_ERROR(CheckHeader(doc, "", &model));
    ASSIGN_OR_RETURN(const Transform t, ReadTransform(doc, ""));
    RETURN_IF_ERROR(DecodeVertices(vertices_seen, t, "", &vertices));
    model.vertex_count = static_cast<int64_t>(vertices.size());
    if (!doc.contains("CityObjects"))
      return absl::InvalidArgumentError("no \"CityObjects\"");
    RETURN_IF_ERROR(ReadObjects(doc["CityObjects"], vertices, options,
                                "CityObjects", &model));
    return model;
  }
  size_t line_no = 0;
  Transform t;
  size_t pos = 0;
  const std::string_view all(text);
  while (pos < all.size()) {
    size_t nl = all.find('\n', pos);
    if (nl == std::string_view::npos) nl = all.size();
    const std::string_view line = all.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (StripWhitespace(line).empty()) continue;
    const std::string lw = StrCat("line ", line_no);
    vertices.clear();
    vertices_seen = false;
    po.path = lw + ".";
    ASSIGN_OR_RETURN(const Json doc, internal::ParseJson(line, lw, po));
    if (line_no == 1) {
      RETURN_IF_ERROR(CheckHeader(doc, "line 1: ", &model));
      ASSIGN_OR_RETURN(t, ReadTransform(doc, "line 1."));
      continue;
    }
    if (!doc.is_object() || !doc.contains("type") || !doc["type"].is_string() ||
        doc["type"].get<std::string>() != "CityJSONFeature") {
      return absl::InvalidArgumentError(
          StrCat(lw, ": expected a CityJSONFeature"));
    }
    RETURN_IF_ERROR(DecodeVertices(vertices_seen, t, lw + ".", &vertices));
    model.vertex_count += static_cast<int64_t>(vertices.size());
    if (!doc.contains("CityObjects"))
      return absl::InvalidArgumentError(StrCat(lw, ": no CityObjects"));
    RETURN_IF_ERROR(ReadObjects(doc["CityObjects"], vertices, options,
                                lw + ".CityObjects", &model));
  }
  return model;
}

}  // namespace

std::string CrsFromReferenceSystem(const std::string& rs) {
  // The EPSG code is the last run of digits after "EPSG".
  const std::string upper = ToUpper(rs);
  const size_t e = upper.find("EPSG");
  if (e == std::string::npos) return "";
  size_t end = upper.size();
  while (end > e && !std::isdigit(static_cast<unsigned char>(upper[end - 1])))
    --end;
  size_t start = end;
  while (start > e &&
         std::isdigit(static_cast<unsigned char>(upper[start - 1])))
    --start;
  if (start == end) return "";
  return "EPSG:" + upper.substr(start, end - start);
}

absl::StatusOr<CityModel> ReadCityJson(std::istream& in,
                                       const CityJsonOptions& options) {
  // Every access above checks the type first; this is the last line of
  // defence, so that a case missed there is a bad request and not an
  // exception unwinding through a server worker.
  try {
    return ReadCityJsonUnguarded(in, options);
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(StrCat("malformed CityJSON: ", e.what()));
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError(
        "out of memory reading the CityJSON document");
  }
}

absl::StatusOr<CityModel> ReadCityJsonFile(const std::string& path,
                                           const CityJsonOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot open ", path));
  return ReadCityJson(in, options);
}

}  // namespace vantage::io
