#include "server/params_mapper.h"

#include <cctype>

#include "core/common/strings.h"
#include "vantage/v1/common.pb.h"

namespace vantage::server {

namespace {

using google::protobuf::FieldDescriptor;

// "DetourMethod" -> "DETOUR_METHOD_".
std::string EnumPrefix(std::string_view enum_name) {
  std::string out;
  for (size_t i = 0; i < enum_name.size(); ++i) {
    const char c = enum_name[i];
    if (i > 0 && std::isupper(static_cast<unsigned char>(c))) out += '_';
    out += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  }
  return out + "_";
}

}  // namespace

std::string EnumChoiceName(std::string_view enum_name,
                           std::string_view value_name) {
  const std::string prefix = EnumPrefix(enum_name);
  std::string_view rest = value_name;
  if (rest.substr(0, prefix.size()) == prefix)
    rest.remove_prefix(prefix.size());
  std::string out;
  for (const char c : rest)
    out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

const FieldDescriptor* ProtoParamsReader::Set(std::string_view name,
                                              int cpp_type) {
  const FieldDescriptor* f =
      message_.GetDescriptor()->FindFieldByName(std::string(name));
  if (f == nullptr || f->is_repeated() || f->cpp_type() != cpp_type) {
    if (status_.ok()) {
      status_ = absl::InternalError(
          StrCat(message_.GetDescriptor()->full_name(), " has no field '", name,
                 "' of the type the parameter table declares"));
    }
    return nullptr;
  }
  return message_.GetReflection()->HasField(message_, f) ? f : nullptr;
}

void ProtoParamsReader::Double(std::string_view name, double& value,
                               const params::Spec& spec) {
  if (const auto* f = Set(name, FieldDescriptor::CPPTYPE_DOUBLE)) {
    value = message_.GetReflection()->GetDouble(message_, f) * spec.scale;
  }
}

void ProtoParamsReader::Int(std::string_view name, int& value,
                            const params::Spec&) {
  if (const auto* f = Set(name, FieldDescriptor::CPPTYPE_INT32)) {
    value = message_.GetReflection()->GetInt32(message_, f);
  }
}

void ProtoParamsReader::Int64(std::string_view name, int64_t& value,
                              const params::Spec&) {
  if (const auto* f = Set(name, FieldDescriptor::CPPTYPE_INT64)) {
    value = message_.GetReflection()->GetInt64(message_, f);
  }
}

void ProtoParamsReader::Uint64(std::string_view name, uint64_t& value,
                               const params::Spec&) {
  if (const auto* f = Set(name, FieldDescriptor::CPPTYPE_UINT64)) {
    value = message_.GetReflection()->GetUInt64(message_, f);
  }
}

void ProtoParamsReader::Bool(std::string_view name, bool& value,
                             const params::Spec&) {
  if (const auto* f = Set(name, FieldDescriptor::CPPTYPE_BOOL)) {
    value = message_.GetReflection()->GetBool(message_, f);
  }
}

void ProtoParamsReader::Enum(std::string_view name, int& index,
                             const std::vector<std::string_view>& names,
                             const params::Spec&) {
  const auto* f = Set(name, FieldDescriptor::CPPTYPE_ENUM);
  if (f == nullptr) return;
  const auto* v = message_.GetReflection()->GetEnum(message_, f);
  const std::string choice = EnumChoiceName(f->enum_type()->name(), v->name());
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == choice) {
      index = static_cast<int>(i);
      return;
    }
  }
  if (status_.ok())
    status_ = params::FieldError(name, StrCat("has no choice ", v->name()));
}

void ProtoParamsReader::OptionalVec3(std::string_view name,
                                     std::optional<Eigen::Vector3d>& value,
                                     const params::Spec&) {
  const auto* f = Set(name, FieldDescriptor::CPPTYPE_MESSAGE);
  if (f == nullptr) return;
  const auto* v = dynamic_cast<const v1::Vec3*>(
      &message_.GetReflection()->GetMessage(message_, f));
  if (v == nullptr) {
    if (status_.ok())
      status_ = absl::InternalError(
          StrCat("field '", name, "' is not a vantage.v1.Vec3"));
    return;
  }
  value = Eigen::Vector3d(v->x(), v->y(), v->z());
}

void ProtoParamsReader::Classes(std::string_view name,
                                std::vector<uint8_t>& value,
                                const params::Spec&) {
  const FieldDescriptor* f =
      message_.GetDescriptor()->FindFieldByName(std::string(name));
  if (f == nullptr || !f->is_repeated() ||
      f->cpp_type() != FieldDescriptor::CPPTYPE_INT32) {
    if (status_.ok()) {
      status_ = absl::InternalError(StrCat(
          message_.GetDescriptor()->full_name(), " has no repeated int32 '",
          name, "' for the class list the parameter table declares"));
    }
    return;
  }
  const auto* refl = message_.GetReflection();
  const int n = refl->FieldSize(message_, f);
  if (n == 0) return;  // unset: the default
  std::vector<uint8_t> out;
  for (int i = 0; i < n; ++i) {
    const int32_t c = refl->GetRepeatedInt32(message_, f, i);
    if (c < 0 || c > 255) {
      if (status_.ok())
        status_ =
            params::FieldError(name, StrCat("LAS classes are 0-255, got ", c));
      return;
    }
    out.push_back(static_cast<uint8_t>(c));
  }
  value = std::move(out);
}

const FieldDescriptor* ProtoParamsReader::Repeated(std::string_view name,
                                                   int cpp_type,
                                                   std::string_view what) {
  const FieldDescriptor* f =
      message_.GetDescriptor()->FindFieldByName(std::string(name));
  if (f == nullptr || !f->is_repeated() || f->cpp_type() != cpp_type) {
    if (status_.ok()) {
      status_ =
          absl::InternalError(StrCat(message_.GetDescriptor()->full_name(),
                                     " has no repeated ", what, " '", name,
                                     "' for the list the parameter table "
                                     "declares"));
    }
    return nullptr;
  }
  const int n = message_.GetReflection()->FieldSize(message_, f);
  if (n > kMaxListParam) {
    if (status_.ok())
      status_ = params::FieldError(
          name, StrCat("has ", n, " entries; at most ", kMaxListParam));
    return nullptr;
  }
  return f;
}

void ProtoParamsReader::Vec3List(std::string_view name,
                                 std::vector<Eigen::Vector3d>& value,
                                 const params::Spec&) {
  const FieldDescriptor* f =
      Repeated(name, FieldDescriptor::CPPTYPE_MESSAGE, "vantage.v1.Vec3");
  if (f == nullptr) return;
  const auto* refl = message_.GetReflection();
  const int n = refl->FieldSize(message_, f);
  if (n == 0) return;
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) {
    const auto* v = dynamic_cast<const v1::Vec3*>(
        &refl->GetRepeatedMessage(message_, f, i));
    if (v == nullptr) {
      if (status_.ok())
        status_ = absl::InternalError(
            StrCat("field '", name, "' is not a list of vantage.v1.Vec3"));
      return;
    }
    out.emplace_back(v->x(), v->y(), v->z());
  }
  value = std::move(out);
}

void ProtoParamsReader::DoubleList(std::string_view name,
                                   std::vector<double>& value,
                                   const params::Spec& spec) {
  const FieldDescriptor* f =
      Repeated(name, FieldDescriptor::CPPTYPE_DOUBLE, "double");
  if (f == nullptr) return;
  const auto* refl = message_.GetReflection();
  const int n = refl->FieldSize(message_, f);
  if (n == 0) return;
  std::vector<double> out;
  for (int i = 0; i < n; ++i)
    out.push_back(refl->GetRepeatedDouble(message_, f, i) * spec.scale);
  value = std::move(out);
}

}  // namespace vantage::server
