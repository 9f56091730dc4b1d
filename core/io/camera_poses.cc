#include "core/io/camera_poses.h"

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <fstream>
#include <numbers>
#include <unordered_map>

#include "core/common/status_macros.h"
#include "core/common/strings.h"
#include "core/io/line_reader.h"

namespace vantage::io {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Projected or geocentric coordinates stay far below this; anything
// larger is a corrupt or hostile value, not a camera position.
constexpr double kMaxCoordinate = 1e9;
constexpr double kMaxAngleDeg = 720.0;
constexpr size_t kMaxIdBytes = 256;

enum class Col {
  kId,
  kX,
  kY,
  kZ,
  kOmega,
  kPhi,
  kKappa,
  kYaw,
  kPitch,
  kRoll,
  kFocalMm,
  kPixelUm,
  kWidthPx,
  kHeightPx,
  kCount
};
constexpr size_t kColCount = static_cast<size_t>(Col::kCount);

constexpr std::array<std::string_view, kColCount> kColNames = {
    "id",  "x",     "y",    "z",        "omega",    "phi",      "kappa",
    "yaw", "pitch", "roll", "focal_mm", "pixel_um", "width_px", "height_px"};

// Header names, lowercase, as vantage, Metashape ("#Label X/Easting
// Y/Northing Z/Altitude Omega Phi Kappa", "PhotoID") and Pix4D
// ("imageName X Y Z Omega Phi Kappa") write them. Other columns (accuracy,
// rotation matrix entries, *_est) are ignored.
std::optional<Col> ColumnFromName(std::string_view raw) {
  std::string n = ToLower(StripWhitespace(raw));
  if (n == "id" || n == "label" || n == "photoid" || n == "imagename" ||
      n == "image" || n == "name" || n == "filename" || n == "photo")
    return Col::kId;
  if (n == "x" || n == "x/easting" || n == "easting" || n == "x/longitude")
    return Col::kX;
  if (n == "y" || n == "y/northing" || n == "northing" || n == "y/latitude")
    return Col::kY;
  if (n == "z" || n == "z/altitude" || n == "altitude" || n == "height")
    return Col::kZ;
  if (n == "omega" || n == "omega_deg") return Col::kOmega;
  if (n == "phi" || n == "phi_deg") return Col::kPhi;
  if (n == "kappa" || n == "kappa_deg") return Col::kKappa;
  if (n == "yaw" || n == "yaw_deg" || n == "heading" || n == "heading_deg")
    return Col::kYaw;
  if (n == "pitch" || n == "pitch_deg") return Col::kPitch;
  if (n == "roll" || n == "roll_deg") return Col::kRoll;
  if (n == "focal_mm") return Col::kFocalMm;
  if (n == "pixel_um") return Col::kPixelUm;
  if (n == "width_px") return Col::kWidthPx;
  if (n == "height_px") return Col::kHeightPx;
  return std::nullopt;
}

// The separator of one line: a tab, else ';', else ',', else runs of
// spaces. Decided per line because Metashape writes a comma-separated
// "# PhotoID, X, Y, ..." header above tab-separated rows.
std::vector<std::string_view> SplitFields(std::string_view line) {
  char sep = 0;
  if (line.find('\t') != std::string_view::npos) {
    sep = '\t';
  } else if (line.find(';') != std::string_view::npos) {
    sep = ';';
  } else if (line.find(',') != std::string_view::npos) {
    sep = ',';
  }
  if (sep == 0) return SplitWhitespace(line);
  std::vector<std::string_view> f = Split(line, sep);
  for (auto& s : f) s = StripWhitespace(s);
  return f;
}

double WrapTwoPi(double a) {
  a = std::fmod(a, kTwoPi);
  if (a < 0) a += kTwoPi;
  return a >= kTwoPi ? 0.0 : a;
}

double WrapPi(double a) {
  a = WrapTwoPi(a + std::numbers::pi) - std::numbers::pi;
  return a;
}

class Parser {
 public:
  explicit Parser(const CameraPoseLimits& limits) : limits_(limits) {}

  absl::Status Line(std::string_view line, int64_t number) {
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.size() > limits_.max_line_bytes) {
      return absl::InvalidArgumentError(StrCat(
          "line ", number, ": longer than ", limits_.max_line_bytes, " bytes"));
    }
    if (!seen_any_ && line.starts_with("\xEF\xBB\xBF")) line.remove_prefix(3);
    seen_any_ = true;
    const std::string_view t = StripWhitespace(line);
    if (t.empty()) return absl::OkStatus();
    if (columns_.empty()) return Header(t, number);
    if (t.front() == '#') return absl::OkStatus();
    return Row(t, number);
  }

  absl::StatusOr<std::vector<CameraPoseRecord>> Finish() {
    if (columns_.empty()) {
      return absl::InvalidArgumentError(
          "no header line naming the columns (id, x, y, z and omega, phi, "
          "kappa or yaw, pitch, roll)");
    }
    if (out_.empty()) {
      return absl::InvalidArgumentError("no camera poses after the header");
    }
    return std::move(out_);
  }

 private:
  // A '#' line is the header only when it names the required columns
  // (Metashape's "#Label X Y Z ..."); otherwise it is a comment.
  absl::Status Header(std::string_view t, int64_t number) {
    const bool commented = t.front() == '#';
    if (commented) t = StripWhitespace(t.substr(1));
    std::vector<std::string_view> names = SplitFields(t);
    // A trailing separator ("id,x,y,z,") is not an extra column.
    if (names.size() > 1 && names.back().empty()) names.pop_back();
    std::vector<std::optional<Col>> cols;
    std::array<int, kColCount> where{};
    where.fill(-1);
    for (size_t i = 0; i < names.size(); ++i) {
      const std::optional<Col> c = ColumnFromName(names[i]);
      cols.push_back(c);
      if (!c) continue;
      const auto k = static_cast<size_t>(*c);
      if (where[k] >= 0) {
        return absl::InvalidArgumentError(
            StrCat("line ", number, ", column ", i + 1, ": column '",
                   EscapeForLog(names[i], 64), "' repeated (as column ",
                   where[k] + 1, ")"));
      }
      where[k] = static_cast<int>(i);
    }
    auto has = [&](Col c) { return where[static_cast<size_t>(c)] >= 0; };
    const bool required =
        has(Col::kId) && has(Col::kX) && has(Col::kY) && has(Col::kZ);
    if (commented && !required) return absl::OkStatus();  // a comment
    std::vector<std::string> missing;
    for (Col c : {Col::kId, Col::kX, Col::kY, Col::kZ}) {
      if (!has(c)) missing.emplace_back(kColNames[static_cast<size_t>(c)]);
    }
    if (!missing.empty()) {
      std::string list;
      for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
      return absl::InvalidArgumentError(StrCat(
          "line ", number, ": header lacks column(s) ", list,
          " (expected id, x, y, z and omega, phi, kappa or yaw, pitch, roll; "
          "got '",
          EscapeForLog(t, 120), "')"));
    }
    const int opk = has(Col::kOmega) + has(Col::kPhi) + has(Col::kKappa);
    const int ypr = has(Col::kYaw) + has(Col::kPitch) + has(Col::kRoll);
    if (opk != 0 && opk != 3) {
      return absl::InvalidArgumentError(StrCat(
          "line ", number, ": header names only some of omega, phi, kappa"));
    }
    if (ypr != 0 && ypr != 3) {
      return absl::InvalidArgumentError(StrCat(
          "line ", number, ": header names only some of yaw, pitch, roll"));
    }
    if (opk == 3 && ypr == 3) {
      return absl::InvalidArgumentError(
          StrCat("line ", number,
                 ": header names both omega, phi, kappa and yaw, pitch, roll "
                 "(give one set)"));
    }
    if (opk == 0 && ypr == 0) {
      return absl::InvalidArgumentError(
          StrCat("line ", number,
                 ": header names no angles (omega, phi, kappa or yaw, pitch, "
                 "roll)"));
    }
    const int intr = has(Col::kFocalMm) + has(Col::kPixelUm) +
                     has(Col::kWidthPx) + has(Col::kHeightPx);
    if (intr != 0 && intr != 4) {
      return absl::InvalidArgumentError(
          StrCat("line ", number,
                 ": intrinsics need all of focal_mm, pixel_um, width_px, "
                 "height_px"));
    }
    omega_phi_kappa_ = opk == 3;
    intrinsics_ = intr == 4;
    columns_ = std::move(cols);
    where_ = where;
    return absl::OkStatus();
  }

  std::string At(int64_t number, size_t col) const {
    return StrCat("line ", number, ", column ", col + 1);
  }

  absl::StatusOr<double> Number(const std::vector<std::string_view>& f, Col c,
                                int64_t number, double lo, double hi) const {
    const auto i = static_cast<size_t>(where_[static_cast<size_t>(c)]);
    const std::optional<double> v = ParseFiniteDouble(f[i]);
    if (!v) {
      return absl::InvalidArgumentError(
          StrCat(At(number, i), " (", kColNames[static_cast<size_t>(c)], "): '",
                 EscapeForLog(f[i], 64), "' is not a finite number"));
    }
    if (*v < lo || *v > hi) {
      return absl::InvalidArgumentError(
          StrCat(At(number, i), " (", kColNames[static_cast<size_t>(c)],
                 "): ", *v, " is outside [", lo, ", ", hi, "]"));
    }
    return *v;
  }

  absl::Status Row(std::string_view t, int64_t number) {
    std::vector<std::string_view> f = SplitFields(t);
    if (f.size() == columns_.size() + 1 && f.back().empty()) f.pop_back();
    if (f.size() != columns_.size()) {
      return absl::InvalidArgumentError(StrCat("line ", number, ": ", f.size(),
                                               " fields, header has ",
                                               columns_.size()));
    }
    if (out_.size() >= limits_.max_rows) {
      return absl::InvalidArgumentError(StrCat(
          "line ", number, ": more than ", limits_.max_rows, " camera poses"));
    }
    CameraPoseRecord r;
    const auto id_col = static_cast<size_t>(where_[0]);
    const std::string_view id = f[id_col];
    if (id.empty() || id.size() > kMaxIdBytes) {
      return absl::InvalidArgumentError(
          StrCat(At(number, id_col), " (id): must be 1 to ", kMaxIdBytes,
                 " bytes, got ", id.size()));
    }
    r.id = std::string(id);
    ASSIGN_OR_RETURN(r.position.x(), Number(f, Col::kX, number, -kMaxCoordinate,
                                            kMaxCoordinate));
    ASSIGN_OR_RETURN(r.position.y(), Number(f, Col::kY, number, -kMaxCoordinate,
                                            kMaxCoordinate));
    ASSIGN_OR_RETURN(r.position.z(), Number(f, Col::kZ, number, -kMaxCoordinate,
                                            kMaxCoordinate));
    if (omega_phi_kappa_) {
      ASSIGN_OR_RETURN(const double omega, Number(f, Col::kOmega, number,
                                                  -kMaxAngleDeg, kMaxAngleDeg));
      ASSIGN_OR_RETURN(const double phi, Number(f, Col::kPhi, number,
                                                -kMaxAngleDeg, kMaxAngleDeg));
      ASSIGN_OR_RETURN(const double kappa, Number(f, Col::kKappa, number,
                                                  -kMaxAngleDeg, kMaxAngleDeg));
      const MissionAngles a = MissionAnglesFromOmegaPhiKappa(
          omega * kDegToRad, phi * kDegToRad, kappa * kDegToRad);
      r.heading_rad = a.heading_rad;
      r.pitch_rad = a.pitch_rad;
      r.roll_rad = a.roll_rad;
    } else {
      ASSIGN_OR_RETURN(const double yaw, Number(f, Col::kYaw, number,
                                                -kMaxAngleDeg, kMaxAngleDeg));
      ASSIGN_OR_RETURN(const double pitch,
                       Number(f, Col::kPitch, number, -90.0, 90.0));
      ASSIGN_OR_RETURN(const double roll, Number(f, Col::kRoll, number,
                                                 -kMaxAngleDeg, kMaxAngleDeg));
      r.heading_rad = WrapTwoPi(yaw * kDegToRad);
      r.pitch_rad = pitch * kDegToRad;
      r.roll_rad = WrapPi(roll * kDegToRad);
    }
    if (intrinsics_) RETURN_IF_ERROR(Intrinsics(f, number, &r));
    const auto [it, inserted] = ids_.emplace(r.id, number);
    if (!inserted) {
      return absl::InvalidArgumentError(StrCat(At(number, id_col), ": id '",
                                               EscapeForLog(r.id, 64),
                                               "' repeats line ", it->second));
    }
    out_.push_back(std::move(r));
    return absl::OkStatus();
  }

  // All four empty: this row has no intrinsics.
  absl::Status Intrinsics(const std::vector<std::string_view>& f,
                          int64_t number, CameraPoseRecord* r) const {
    int empty = 0;
    for (Col c : {Col::kFocalMm, Col::kPixelUm, Col::kWidthPx, Col::kHeightPx})
      empty += f[static_cast<size_t>(where_[static_cast<size_t>(c)])].empty();
    if (empty == 4) return absl::OkStatus();
    CameraIntrinsics in;
    ASSIGN_OR_RETURN(const double focal_mm,
                     Number(f, Col::kFocalMm, number, 1e-3, 2000.0));
    ASSIGN_OR_RETURN(const double pixel_um,
                     Number(f, Col::kPixelUm, number, 1e-3, 1000.0));
    ASSIGN_OR_RETURN(const double w,
                     Number(f, Col::kWidthPx, number, 1.0, 200000.0));
    ASSIGN_OR_RETURN(const double h,
                     Number(f, Col::kHeightPx, number, 1.0, 200000.0));
    if (w != std::floor(w) || h != std::floor(h)) {
      return absl::InvalidArgumentError(
          StrCat("line ", number, ": width_px and height_px must be integers"));
    }
    in.focal_length_m = focal_mm * 1e-3;
    in.pixel_size_m = pixel_um * 1e-6;
    in.width_px = static_cast<int>(w);
    in.height_px = static_cast<int>(h);
    r->intrinsics = in;
    return absl::OkStatus();
  }

  CameraPoseLimits limits_;
  bool seen_any_ = false;
  std::vector<std::optional<Col>> columns_;
  std::array<int, kColCount> where_{};
  bool omega_phi_kappa_ = false;
  bool intrinsics_ = false;
  std::unordered_map<std::string, int64_t> ids_;
  std::vector<CameraPoseRecord> out_;
};

absl::Status CheckLimits(const CameraPoseLimits& limits) {
  if (limits.max_rows == 0 || limits.max_line_bytes == 0) {
    return absl::InvalidArgumentError(
        "camera pose limits must be positive (max_rows, max_line_bytes)");
  }
  return absl::OkStatus();
}

}  // namespace

MissionAngles MissionAnglesFromOmegaPhiKappa(double omega_rad, double phi_rad,
                                             double kappa_rad) {
  // M's columns are the camera's right, up and back axes in the world
  // frame (x east, y north, z up): M = R_x(omega) R_y(phi) R_z(kappa), the
  // PATB convention of Pix4D and Metashape (X_cam = M^T (X - X0), the
  // camera looking along -z_cam; all zero is nadir, image top to north).
  const Eigen::Matrix3d m =
      (Eigen::AngleAxisd(omega_rad, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(phi_rad, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(kappa_rad, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  // The mission angles build the same matrix as
  //   M = R_z(-heading) R_x(pitch + pi/2) R_z(-roll):
  // R_x(pi/2) turns the nadir camera to look north with the image top up,
  // R_x(pitch) tilts it about its right axis, R_z(-heading) turns it
  // clockwise about the vertical, R_z(-roll) rotates the image clockwise
  // about the optical axis seen from behind. That is a z-x-z Euler
  // decomposition M = R_z(a) R_x(b) R_z(c) with b in [0, pi]:
  //   M(2,2) = cos b, (M(0,2), M(1,2)) = sin b (sin a, -cos a),
  //   (M(2,0), M(2,1)) = sin b (sin c, cos c).
  const double b = std::acos(std::clamp(m(2, 2), -1.0, 1.0));
  double a = 0, c = 0;
  if (std::sin(b) > 1e-9) {
    a = std::atan2(m(0, 2), -m(1, 2));
    c = std::atan2(m(2, 0), m(2, 1));
  } else {
    // Straight down (or up): only a + c (or a - c) is defined; the heading
    // is then where the image top points and the roll is 0.
    a = std::atan2(m(1, 0), m(0, 0));
  }
  MissionAngles out;
  out.heading_rad = WrapTwoPi(-a);
  out.pitch_rad = b - std::numbers::pi / 2;
  out.roll_rad = WrapPi(-c);
  return out;
}

absl::StatusOr<std::vector<CameraPoseRecord>> ParseCameraPoses(
    std::string_view text, const CameraPoseLimits& limits) {
  RETURN_IF_ERROR(CheckLimits(limits));
  Parser parser(limits);
  int64_t number = 0;
  while (!text.empty()) {
    ++number;
    const size_t nl = text.find('\n');
    const std::string_view line = text.substr(0, nl);
    RETURN_IF_ERROR(parser.Line(line, number));
    if (nl == std::string_view::npos) break;
    text.remove_prefix(nl + 1);
  }
  return parser.Finish();
}

absl::StatusOr<std::vector<CameraPoseRecord>> ReadCameraPosesFile(
    const std::string& path, const CameraPoseLimits& limits) {
  RETURN_IF_ERROR(CheckLimits(limits));
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot open '", path, "'"));
  // Holds one line at a time: a hostile file is refused at its first
  // over-long line without reading the rest into memory.
  LineReader reader(in, limits.max_line_bytes);
  Parser parser(limits);
  std::string_view line;
  while (true) {
    ASSIGN_OR_RETURN(const bool more, reader.Next(&line));
    if (!more) break;
    RETURN_IF_ERROR(parser.Line(line, reader.line_number()));
  }
  return parser.Finish();
}

}  // namespace vantage::io
