#include "core/common/params.h"

#include <sstream>

#include "absl/strings/cord.h"
#include "core/common/strings.h"

namespace vantage::params {

namespace {

std::string Num(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

}  // namespace

std::string_view ParamTypeName(ParamType type) {
  switch (type) {
    case ParamType::kDouble:
      return "double";
    case ParamType::kInt:
      return "int";
    case ParamType::kUint64:
      return "uint64";
    case ParamType::kBool:
      return "bool";
    case ParamType::kEnum:
      return "enum";
    case ParamType::kVec3:
      return "vec3";
    case ParamType::kClassList:
      return "class_list";
    case ParamType::kVec3List:
      return "vec3_list";
    case ParamType::kDoubleList:
      return "double_list";
  }
  return "unknown";
}

std::string ParamInfo::DefaultText() const {
  switch (type) {
    case ParamType::kBool:
      return default_value != 0 ? "true" : "false";
    case ParamType::kEnum: {
      if (!(default_value >= 0 &&
            default_value < static_cast<double>(choices.size())))
        return "";
      return choices[static_cast<size_t>(default_value)];
    }
    case ParamType::kVec3:
      return has_default ? "set" : "none";
    case ParamType::kClassList: {
      std::string out;
      for (const int c : default_list) out += StrCat(out.empty() ? "" : ",", c);
      return out;
    }
    case ParamType::kVec3List:
      return has_default ? "set" : "none";
    case ParamType::kDoubleList: {
      std::string out;
      for (const double d : default_doubles)
        out += StrCat(out.empty() ? "" : ",", Num(d));
      return out.empty() ? "none" : out;
    }
    default:
      return Num(default_value);
  }
}

std::string ParamInfo::RangeText() const {
  const bool lo = std::isfinite(min);
  const bool hi = std::isfinite(max);
  if (type == ParamType::kEnum || type == ParamType::kBool ||
      type == ParamType::kVec3 || type == ParamType::kClassList ||
      type == ParamType::kVec3List)
    return "";
  if (!lo && !hi) return "";
  return StrCat(lo ? (min_exclusive ? "(" : "[") : "(", lo ? Num(min) : "-inf",
                ", ", hi ? Num(max) : "inf", hi ? "]" : ")");
}

void ValidateVisitor::Number(std::string_view name, double v,
                             const Spec& spec) {
  const bool below = spec.min_exclusive ? !(v > spec.min) : !(v >= spec.min);
  if (!std::isfinite(v) || below || !(v <= spec.max)) {
    ParamInfo info;
    info.min = spec.min;
    info.max = spec.max;
    info.min_exclusive = spec.min_exclusive;
    Fail(name,
         StrCat("must be in ", info.RangeText(), spec.unit.empty() ? "" : " ",
                spec.unit, ", got ", Num(v)));
  }
}

void ValidateVisitor::Double(std::string_view name, double& value,
                             const Spec& spec) {
  Number(name, value / spec.scale, spec);
}
void ValidateVisitor::Int(std::string_view name, int& value, const Spec& spec) {
  Number(name, static_cast<double>(value), spec);
}
void ValidateVisitor::Int64(std::string_view name, int64_t& value,
                            const Spec& spec) {
  Number(name, static_cast<double>(value), spec);
}
void ValidateVisitor::Enum(std::string_view name, int& index,
                           const std::vector<std::string_view>& names,
                           const Spec&) {
  if (index < 0 || index >= static_cast<int>(names.size()))
    Fail(name, "unknown choice");
}
void ValidateVisitor::OptionalVec3(std::string_view name,
                                   std::optional<Eigen::Vector3d>& value,
                                   const Spec& spec) {
  if (value && !value->allFinite()) {
    Fail(name, "must have finite x, y, z");
  } else if (value &&
             (value->minCoeff() < spec.min || value->maxCoeff() > spec.max)) {
    ParamInfo info;
    info.min = spec.min;
    info.max = spec.max;
    Fail(name, StrCat("x, y, z must be in ", info.RangeText(),
                      spec.unit.empty() ? "" : " ", spec.unit));
  }
}

void ValidateVisitor::Fail(std::string_view field, std::string description) {
  // Tabs and newlines delimit the payload; a field name may echo a client's
  // label key.
  const auto clean = [](std::string t) {
    for (char& c : t) {
      if (c == '\t' || c == '\n' || c == '\r') c = ' ';
    }
    return t;
  };
  violations_.emplace_back(clean(std::string(field)),
                           clean(std::move(description)));
}

absl::Status ValidateVisitor::status() const {
  if (violations_.empty()) return absl::OkStatus();
  std::string message;
  std::string payload;
  for (const auto& [field, what] : violations_) {
    if (!message.empty()) message += "; ";
    message += StrCat(field, " ", what);
    payload += StrCat(field, "\t", what, "\n");
  }
  absl::Status s = absl::InvalidArgumentError(message);
  s.SetPayload(kFieldViolationsPayload, absl::Cord(payload));
  return s;
}

ParamInfo& DescribeVisitor::Add(std::string_view name, ParamType type,
                                const Spec& spec) {
  ParamInfo& p = params_.emplace_back();
  p.name = std::string(name);
  p.type = type;
  p.unit = std::string(spec.unit);
  p.min = spec.min;
  p.max = spec.max;
  p.min_exclusive = spec.min_exclusive;
  p.help = std::string(spec.help);
  return p;
}

void DescribeVisitor::Double(std::string_view name, double& value,
                             const Spec& spec) {
  Add(name, ParamType::kDouble, spec).default_value = value / spec.scale;
}
void DescribeVisitor::Int(std::string_view name, int& value, const Spec& spec) {
  Add(name, ParamType::kInt, spec).default_value = value;
}
void DescribeVisitor::Int64(std::string_view name, int64_t& value,
                            const Spec& spec) {
  Add(name, ParamType::kInt, spec).default_value = static_cast<double>(value);
}
void DescribeVisitor::Uint64(std::string_view name, uint64_t& value,
                             const Spec& spec) {
  Add(name, ParamType::kUint64, spec).default_value =
      static_cast<double>(value);
}
void DescribeVisitor::Bool(std::string_view name, bool& value,
                           const Spec& spec) {
  Add(name, ParamType::kBool, spec).default_value = value ? 1 : 0;
}
void DescribeVisitor::Enum(std::string_view name, int& index,
                           const std::vector<std::string_view>& names,
                           const Spec& spec) {
  ParamInfo& p = Add(name, ParamType::kEnum, spec);
  p.default_value = index;
  for (const auto n : names) p.choices.emplace_back(n);
}
void DescribeVisitor::OptionalVec3(std::string_view name,
                                   std::optional<Eigen::Vector3d>& value,
                                   const Spec& spec) {
  Add(name, ParamType::kVec3, spec).has_default = value.has_value();
}

void ValidateVisitor::Classes(std::string_view name,
                              std::vector<uint8_t>& value, const Spec&) {
  if (value.empty()) Fail(name, "must name at least one class");
}

void DescribeVisitor::Classes(std::string_view name,
                              std::vector<uint8_t>& value, const Spec& spec) {
  ParamInfo& p = Add(name, ParamType::kClassList, spec);
  p.default_list.assign(value.begin(), value.end());
}

void ValidateVisitor::Vec3List(std::string_view name,
                               std::vector<Eigen::Vector3d>& value,
                               const Spec& spec) {
  for (size_t i = 0; i < value.size(); ++i) {
    std::optional<Eigen::Vector3d> one = value[i];
    OptionalVec3(StrCat(name, "[", i, "]"), one, spec);
  }
}

void ValidateVisitor::DoubleList(std::string_view name,
                                 std::vector<double>& value, const Spec& spec) {
  for (size_t i = 0; i < value.size(); ++i)
    Number(StrCat(name, "[", i, "]"), value[i] / spec.scale, spec);
}

void DescribeVisitor::Vec3List(std::string_view name,
                               std::vector<Eigen::Vector3d>& value,
                               const Spec& spec) {
  Add(name, ParamType::kVec3List, spec).has_default = !value.empty();
}

void DescribeVisitor::DoubleList(std::string_view name,
                                 std::vector<double>& value, const Spec& spec) {
  ParamInfo& p = Add(name, ParamType::kDoubleList, spec);
  for (const double d : value) p.default_doubles.push_back(d / spec.scale);
}

std::vector<std::pair<std::string, std::string>> FieldViolations(
    const absl::Status& status) {
  std::vector<std::pair<std::string, std::string>> out;
  const auto payload = status.GetPayload(kFieldViolationsPayload);
  if (!payload) return out;
  std::istringstream in{std::string(*payload)};
  std::string line;
  while (std::getline(in, line)) {
    const auto tab = line.find('\t');
    if (tab == std::string::npos) continue;
    out.emplace_back(line.substr(0, tab), line.substr(tab + 1));
  }
  return out;
}

absl::Status FieldError(std::string_view field, std::string_view description) {
  ValidateVisitor v;
  v.Fail(field, std::string(description));
  return v.status();
}

}  // namespace vantage::params
