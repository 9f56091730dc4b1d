#pragma once

// One table per options struct: the single place where a job parameter's
// API name, unit, range and meaning are written down. Its default is the
// struct's default member initialiser.
//
// An options struct exposes its parameters with a member template
//
//   template <typename V> void VisitParams(V& v) {
//     v.Double("gsd_m", gsd_m, {.unit = "m", .min = 0.001, .max = 1,
//                               .help = "required ground sampling distance"});
//     camera.VisitParams(v);  // nested structs add theirs
//   }
//
// and every consumer is a visitor over it: ValidateParams() checks ranges
// and names the field, DescribeParams() lists name/type/unit/default/range
// for DescribeJobTypes, the CLI and the docs, and the server's proto mapper
// copies typed proto fields into the struct by name (server/params_mapper).
// So a default, a range or a unit exists exactly once.
//
// Units: the table is in API units (degrees, millimetres, ...) and `scale`
// converts to the SI value the struct holds: core = api * scale.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"

namespace vantage::params {

inline constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

struct Spec {
  std::string_view unit;
  // core value = api value * scale.
  double scale = 1.0;
  // Inclusive bounds in API units unless the *_exclusive flag is set.
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  std::string_view help;
};

// kClassList: a set of LAS classification codes (0-255), e.g. {1, 6}.
// kVec3List: points, e.g. one takeoff site per drone; kDoubleList: numbers,
// e.g. one range per drone. Both may be empty (the default "none").
enum class ParamType {
  kDouble,
  kInt,
  kUint64,
  kBool,
  kEnum,
  kVec3,
  kClassList,
  kVec3List,
  kDoubleList
};
std::string_view ParamTypeName(ParamType type);

// One parameter as DescribeParams() reports it (API units).
struct ParamInfo {
  std::string name;
  ParamType type = ParamType::kDouble;
  std::string unit;
  double default_value = 0;  // numbers and bools; enums: index in choices
  bool has_default = true;   // false for an optional Vec3 without default
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  std::vector<std::string> choices;     // enums, in API spelling ("local")
  std::vector<int> default_list;        // class lists
  std::vector<double> default_doubles;  // double lists (API units)
  std::string help;
  // The default as text, e.g. "0.02", "true", "local", "none", "1,6".
  std::string DefaultText() const;
  // The range as text, e.g. "[0.001, 1]", "(0, 3600]", "" when unbounded.
  std::string RangeText() const;
};

// Enum parameters: visitors see the choice index; VisitEnum maps it back.
template <typename E>
struct Choice {
  std::string_view name;
  E value;
};

template <typename V, typename E, size_t N>
void VisitEnum(V& v, std::string_view name, E& value,
               const Choice<E> (&choices)[N], const Spec& spec) {
  std::vector<std::string_view> names;
  int index = -1;  // a value outside the table stays -1: invalid, not choice 0
  for (size_t i = 0; i < N; ++i) {
    names.push_back(choices[i].name);
    if (choices[i].value == value) index = static_cast<int>(i);
  }
  v.Enum(name, index, names, spec);
  if (index >= 0 && index < static_cast<int>(N)) value = choices[index].value;
}

// Checks every value against its Spec. Collects all violations.
class ValidateVisitor {
 public:
  void Double(std::string_view name, double& value, const Spec& spec);
  void Int(std::string_view name, int& value, const Spec& spec);
  void Int64(std::string_view name, int64_t& value, const Spec& spec);
  void Uint64(std::string_view, uint64_t&, const Spec&) {}
  void Bool(std::string_view, bool&, const Spec&) {}
  void Enum(std::string_view name, int& index,
            const std::vector<std::string_view>& names, const Spec& spec);
  void OptionalVec3(std::string_view name,
                    std::optional<Eigen::Vector3d>& value, const Spec& spec);
  void Classes(std::string_view name, std::vector<uint8_t>& value,
               const Spec& spec);
  void Vec3List(std::string_view name, std::vector<Eigen::Vector3d>& value,
                const Spec& spec);
  void DoubleList(std::string_view name, std::vector<double>& value,
                  const Spec& spec);

  // Adds a cross-field violation (e.g. start_overlap > max_overlap).
  void Fail(std::string_view field, std::string description);
  absl::Status status() const;

 private:
  void Number(std::string_view name, double api_value, const Spec& spec);
  std::vector<std::pair<std::string, std::string>> violations_;
};

// Lists every parameter with its default taken from the visited object.
class DescribeVisitor {
 public:
  void Double(std::string_view name, double& value, const Spec& spec);
  void Int(std::string_view name, int& value, const Spec& spec);
  void Int64(std::string_view name, int64_t& value, const Spec& spec);
  void Uint64(std::string_view name, uint64_t& value, const Spec& spec);
  void Bool(std::string_view name, bool& value, const Spec& spec);
  void Enum(std::string_view name, int& index,
            const std::vector<std::string_view>& names, const Spec& spec);
  void OptionalVec3(std::string_view name,
                    std::optional<Eigen::Vector3d>& value, const Spec& spec);
  void Classes(std::string_view name, std::vector<uint8_t>& value,
               const Spec& spec);
  void Vec3List(std::string_view name, std::vector<Eigen::Vector3d>& value,
                const Spec& spec);
  void DoubleList(std::string_view name, std::vector<double>& value,
                  const Spec& spec);

  const std::vector<ParamInfo>& params() const { return params_; }

 private:
  ParamInfo& Add(std::string_view name, ParamType type, const Spec& spec);
  std::vector<ParamInfo> params_;
};

// InvalidArgument naming every field that is out of range, with the
// violations as payload (see FieldViolations) so the server can send them
// as google.rpc.BadRequest. Options that have cross-field rules define
// `void CheckCrossFields(ValidateVisitor&) const`.
template <typename Options>
absl::Status ValidateParams(const Options& options) {
  Options copy = options;  // visitors take mutable references
  ValidateVisitor v;
  copy.VisitParams(v);
  if constexpr (requires { options.CheckCrossFields(v); })
    options.CheckCrossFields(v);
  return v.status();
}

template <typename Options>
std::vector<ParamInfo> DescribeParams(const Options& defaults = Options()) {
  Options copy = defaults;
  DescribeVisitor v;
  copy.VisitParams(v);
  return v.params();
}

// The payload key of the field violations on a status from ValidateParams:
// "field\tdescription" lines.
inline constexpr char kFieldViolationsPayload[] =
    "vantage.dev/field-violations";
std::vector<std::pair<std::string, std::string>> FieldViolations(
    const absl::Status& status);
// An InvalidArgument status with one field violation attached.
absl::Status FieldError(std::string_view field, std::string_view description);

}  // namespace vantage::params
