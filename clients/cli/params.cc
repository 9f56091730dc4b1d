#include "clients/cli/params.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

namespace vantage::cli {
namespace {

using google::protobuf::FieldDescriptor;
using Json = nlohmann::json;

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return out;
}

// "SOLVER_" for an enum whose zero value is SOLVER_UNSPECIFIED (the API's
// convention); "" for an enum without one.
std::string EnumPrefix(const google::protobuf::EnumDescriptor& type) {
  constexpr std::string_view kUnspecified = "UNSPECIFIED";
  const auto* zero = type.FindValueByNumber(0);
  if (zero == nullptr) return "";
  const std::string& name = zero->name();
  if (name.size() < kUnspecified.size() ||
      name.compare(name.size() - kUnspecified.size(), kUnspecified.size(),
                   kUnspecified) != 0) {
    return "";
  }
  return name.substr(0, name.size() - kUnspecified.size());
}

std::string FieldNames(const google::protobuf::Descriptor& type) {
  std::string out;
  for (int i = 0; i < type.field_count(); ++i) {
    if (i > 0) out += ", ";
    out += type.field(i)->name();
  }
  return out;
}

std::string Expected(const FieldDescriptor& field) {
  switch (field.cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
    case FieldDescriptor::CPPTYPE_FLOAT:
      return "a number";
    case FieldDescriptor::CPPTYPE_INT32:
    case FieldDescriptor::CPPTYPE_INT64:
      return "an integer";
    case FieldDescriptor::CPPTYPE_UINT32:
    case FieldDescriptor::CPPTYPE_UINT64:
      return "a non-negative integer";
    case FieldDescriptor::CPPTYPE_BOOL:
      return "true or false";
    case FieldDescriptor::CPPTYPE_ENUM:
      return "one of " + EnumChoices(*field.enum_type());
    case FieldDescriptor::CPPTYPE_STRING:
      return "a string";
    case FieldDescriptor::CPPTYPE_MESSAGE:
      return "an object with " + FieldNames(*field.message_type());
  }
  return "a value";
}

absl::Status WrongType(const std::string& key, const FieldDescriptor& field,
                       const Json& value) {
  return absl::InvalidArgumentError(fmt::format(
      "param '{}' takes {}, got {}", key, Expected(field),
      value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)));
}

absl::Status WrongList(const std::string& key, const Json& value) {
  return absl::InvalidArgumentError(fmt::format(
      "param '{}' takes a list of integers (e.g. 1,6 or [1,6]), got {}", key,
      value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)));
}

// An integral JSON number within [lo, hi]; std::nullopt otherwise.
template <typename T>
std::optional<T> IntegerIn(const Json& value) {
  constexpr T kLo = std::numeric_limits<T>::lowest();
  constexpr T kHi = std::numeric_limits<T>::max();
  if (value.is_number_unsigned()) {
    const auto v = value.get<uint64_t>();
    if (v > static_cast<uint64_t>(kHi)) return std::nullopt;
    return static_cast<T>(v);
  }
  if (value.is_number_integer()) {
    const auto v = value.get<int64_t>();
    if constexpr (std::is_unsigned_v<T>) {
      if (v < 0) return std::nullopt;
      if (static_cast<uint64_t>(v) > static_cast<uint64_t>(kHi)) {
        return std::nullopt;
      }
    } else {
      if (v < static_cast<int64_t>(kLo) || v > static_cast<int64_t>(kHi)) {
        return std::nullopt;
      }
    }
    return static_cast<T>(v);
  }
  if (value.is_number_float()) {
    // 3.0 from a JSON file is the integer 3, as in proto3 JSON; 2^63 and
    // beyond do not convert exactly, so they are out of range.
    const double d = value.get<double>();
    if (!std::isfinite(d) || d != std::trunc(d)) return std::nullopt;
    if (d < static_cast<double>(kLo) || d >= static_cast<double>(kHi)) {
      return std::nullopt;
    }
    return static_cast<T>(d);
  }
  return std::nullopt;
}

absl::Status FillMessage(const Json& params, const std::string& prefix,
                         google::protobuf::Message* message);

absl::Status FillMessage(const Json& params, const std::string& prefix,
                         google::protobuf::Message* message);

absl::Status WrongVec3(const std::string& key, const Json& value) {
  return absl::InvalidArgumentError(fmt::format(
      "param '{}' takes points x,y,z (e.g. 85000,447000,0 or "
      "[[85000,447000,0],[85100,447000,0]] or 1,2,3;4,5,6), got {}",
      key,
      value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)));
}

absl::Status WrongNumbers(const std::string& key, const Json& value) {
  return absl::InvalidArgumentError(fmt::format(
      "param '{}' takes a list of numbers (e.g. 900,1200 or [900,1200]), got "
      "{}",
      key,
      value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)));
}

bool IsVec3(const FieldDescriptor& field) {
  return field.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE &&
         field.message_type()->full_name() == "vantage.v1.Vec3";
}

// A JSON value from a --set text: "[...]" parsed as JSON, anything else kept.
Json MaybeJson(const Json& value) {
  if (!value.is_string()) return value;
  const std::string& t = value.get_ref<const std::string&>();
  if (t.size() >= 2 && t.front() == '[' && t.back() == ']') {
    Json j = Json::parse(t, nullptr, /*allow_exceptions=*/false);
    if (!j.is_discarded()) return j;
  }
  return value;
}

std::optional<double> FiniteNumber(const Json& v) {
  if (v.is_string()) {
    const Json n = Json::parse(v.get<std::string>(), nullptr,
                               /*allow_exceptions=*/false);
    if (n.is_discarded() || n.is_string()) return std::nullopt;
    return FiniteNumber(n);
  }
  if (!v.is_number()) return std::nullopt;
  const double d = v.get<double>();
  if (!std::isfinite(d)) return std::nullopt;
  return d;
}

// Splits "a,b c" (or "[a,b]") into its parts.
std::vector<Json> SplitText(std::string text) {
  if (text.size() >= 2 && text.front() == '[' && text.back() == ']')
    text = text.substr(1, text.size() - 2);
  std::replace(text.begin(), text.end(), ',', ' ');
  std::istringstream parts(text);
  std::vector<Json> out;
  std::string part;
  while (parts >> part) out.emplace_back(part);
  return out;
}

// {x, y, z}, [x, y, z] or "x,y,z".
std::optional<std::array<double, 3>> Vec3From(const Json& raw) {
  const Json value = MaybeJson(raw);
  std::vector<Json> parts;
  if (value.is_object()) {
    for (const char* k : {"x", "y", "z"}) {
      if (!value.contains(k)) return std::nullopt;
      parts.push_back(value.at(k));
    }
    if (value.size() != 3) return std::nullopt;
  } else if (value.is_array()) {
    parts.assign(value.begin(), value.end());
  } else if (value.is_string()) {
    parts = SplitText(value.get<std::string>());
  } else {
    return std::nullopt;
  }
  if (parts.size() != 3) return std::nullopt;
  std::array<double, 3> out{};
  for (size_t i = 0; i < 3; ++i) {
    const auto d = FiniteNumber(parts[i]);
    if (!d) return std::nullopt;
    out[i] = *d;
  }
  return out;
}

void FillVec3(const std::array<double, 3>& v, google::protobuf::Message* m) {
  const auto* d = m->GetDescriptor();
  const auto* r = m->GetReflection();
  r->SetDouble(m, d->FindFieldByName("x"), v[0]);
  r->SetDouble(m, d->FindFieldByName("y"), v[1]);
  r->SetDouble(m, d->FindFieldByName("z"), v[2]);
}

// Lists: integers (LAS classes: [1, 6], "1,6" or 6), numbers (ranges:
// [900, 1200], "900,1200" or 900) and points (takeoff sites:
// [[x,y,z], ...], "x,y,z;x,y,z" or one point).
absl::Status SetList(const Json& raw, const std::string& key,
                     const FieldDescriptor& field,
                     google::protobuf::Message* message) {
  const auto* refl = message->GetReflection();
  const Json value = MaybeJson(raw);
  if (IsVec3(field)) {
    std::vector<Json> items;
    if (value.is_array() && !value.empty() && !value[0].is_number()) {
      items.assign(value.begin(), value.end());
    } else if (value.is_string()) {
      std::istringstream parts(value.get<std::string>());
      std::string part;
      while (std::getline(parts, part, ';')) {
        if (part.find_first_not_of(' ') != std::string::npos)
          items.emplace_back(part);
      }
    } else {
      items.push_back(value);  // one point
    }
    if (items.empty()) return WrongVec3(key, raw);
    refl->ClearField(message, &field);
    for (size_t i = 0; i < items.size(); ++i) {
      google::protobuf::Message* point = refl->AddMessage(message, &field);
      if (items[i].is_object()) {
        // {x, y, z} (also from dotted keys): named fields, typed errors.
        const std::string prefix =
            items.size() == 1 ? key + "." : fmt::format("{}[{}].", key, i);
        if (auto st = FillMessage(items[i], prefix, point); !st.ok()) return st;
        continue;
      }
      const auto v = Vec3From(items[i]);
      if (!v) return WrongVec3(key, raw);
      FillVec3(*v, point);
    }
    return absl::OkStatus();
  }
  const bool integers = field.cpp_type() == FieldDescriptor::CPPTYPE_INT32;
  if (!integers && field.cpp_type() != FieldDescriptor::CPPTYPE_DOUBLE) {
    return absl::InvalidArgumentError(fmt::format(
        "param '{}' is a list, which the CLI cannot set; use the API", key));
  }
  const auto wrong = [&] {
    return integers ? WrongList(key, raw) : WrongNumbers(key, raw);
  };
  std::vector<Json> items;
  if (value.is_array()) {
    items.assign(value.begin(), value.end());
  } else if (value.is_string()) {
    for (const Json& part : SplitText(value.get<std::string>())) {
      Json v = Json::parse(part.get<std::string>(), nullptr,
                           /*allow_exceptions=*/false);
      if (v.is_discarded()) return wrong();
      items.push_back(v);
    }
  } else {
    items.push_back(value);
  }
  if (items.empty()) return wrong();
  refl->ClearField(message, &field);
  for (const Json& item : items) {
    if (integers) {
      const auto v = IntegerIn<int32_t>(item);
      if (!v) return wrong();
      refl->AddInt32(message, &field, *v);
    } else {
      if (!item.is_number() || !std::isfinite(item.get<double>()))
        return wrong();
      refl->AddDouble(message, &field, item.get<double>());
    }
  }
  return absl::OkStatus();
}

absl::Status SetField(const Json& value, const std::string& key,
                      const FieldDescriptor& field,
                      google::protobuf::Message* message) {
  const auto* refl = message->GetReflection();
  if (field.is_repeated()) return SetList(value, key, field, message);
  if (IsVec3(field) && (value.is_array() || value.is_string())) {
    const auto v = Vec3From(value);
    if (!v) return WrongVec3(key, value);
    FillVec3(*v, refl->MutableMessage(message, &field));
    return absl::OkStatus();
  }
  switch (field.cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
    case FieldDescriptor::CPPTYPE_FLOAT: {
      if (!value.is_number()) return WrongType(key, field, value);
      const double d = value.get<double>();
      if (!std::isfinite(d)) return WrongType(key, field, value);
      if (field.cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE) {
        refl->SetDouble(message, &field, d);
      } else {
        refl->SetFloat(message, &field, static_cast<float>(d));
      }
      return absl::OkStatus();
    }
    case FieldDescriptor::CPPTYPE_INT32: {
      const auto v = IntegerIn<int32_t>(value);
      if (!v) return WrongType(key, field, value);
      refl->SetInt32(message, &field, *v);
      return absl::OkStatus();
    }
    case FieldDescriptor::CPPTYPE_INT64: {
      const auto v = IntegerIn<int64_t>(value);
      if (!v) return WrongType(key, field, value);
      refl->SetInt64(message, &field, *v);
      return absl::OkStatus();
    }
    case FieldDescriptor::CPPTYPE_UINT32: {
      const auto v = IntegerIn<uint32_t>(value);
      if (!v) return WrongType(key, field, value);
      refl->SetUInt32(message, &field, *v);
      return absl::OkStatus();
    }
    case FieldDescriptor::CPPTYPE_UINT64: {
      const auto v = IntegerIn<uint64_t>(value);
      if (!v) return WrongType(key, field, value);
      refl->SetUInt64(message, &field, *v);
      return absl::OkStatus();
    }
    case FieldDescriptor::CPPTYPE_BOOL:
      if (!value.is_boolean()) return WrongType(key, field, value);
      refl->SetBool(message, &field, value.get<bool>());
      return absl::OkStatus();
    case FieldDescriptor::CPPTYPE_ENUM: {
      if (!value.is_string()) return WrongType(key, field, value);
      const auto v =
          EnumFromChoice(*field.enum_type(), value.get<std::string>());
      if (!v) return WrongType(key, field, value);
      refl->SetEnumValue(message, &field, *v);
      return absl::OkStatus();
    }
    case FieldDescriptor::CPPTYPE_STRING:
      if (!value.is_string()) return WrongType(key, field, value);
      refl->SetString(message, &field, value.get<std::string>());
      return absl::OkStatus();
    case FieldDescriptor::CPPTYPE_MESSAGE:
      if (!value.is_object()) return WrongType(key, field, value);
      return FillMessage(value, key + ".",
                         refl->MutableMessage(message, &field));
  }
  return WrongType(key, field, value);
}

absl::Status FillMessage(const Json& params, const std::string& prefix,
                         google::protobuf::Message* message) {
  const auto& type = *message->GetDescriptor();
  for (const auto& [name, value] : params.items()) {
    const std::string key = prefix + name;
    const FieldDescriptor* field = type.FindFieldByName(name);
    if (field == nullptr) {
      return absl::InvalidArgumentError(fmt::format(
          "unknown param '{}' for {} (known: {}; `vantage job types` "
          "describes them)",
          key,
          prefix.empty() ? type.name() : prefix.substr(0, prefix.size() - 1),
          FieldNames(type)));
    }
    if (value.is_null()) continue;
    if (auto st = SetField(value, key, *field, message); !st.ok()) return st;
  }
  return absl::OkStatus();
}

}  // namespace

Json ParseSetValue(std::string_view text) {
  if (text == "true") return true;
  if (text == "false") return false;
  if (text.size() >= 2 && text.front() == '"' && text.back() == '"') {
    return std::string(text.substr(1, text.size() - 2));
  }
  Json number = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!number.is_discarded() && number.is_number()) return number;
  return std::string(text);
}

absl::Status ApplySet(std::string_view assignment, Json* params,
                      std::set<std::string>* seen) {
  const size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    return absl::InvalidArgumentError(fmt::format(
        "--set takes key=value, got '{}'", std::string(assignment)));
  }
  const std::string key(assignment.substr(0, eq));
  const Json value = ParseSetValue(assignment.substr(eq + 1));
  if (!seen->insert(key).second) {
    return absl::InvalidArgumentError(fmt::format("--set {} given twice", key));
  }
  // A key that is a prefix of another --set key ("takeoff" and
  // "takeoff.x") cannot be both a value and an object.
  for (const auto& other : *seen) {
    if (other.size() > key.size() && other.compare(0, key.size(), key) == 0 &&
        other[key.size()] == '.') {
      return absl::InvalidArgumentError(
          fmt::format("--set {} conflicts with --set {}", key, other));
    }
    if (key.size() > other.size() && key.compare(0, other.size(), other) == 0 &&
        key[other.size()] == '.') {
      return absl::InvalidArgumentError(
          fmt::format("--set {} conflicts with --set {}", key, other));
    }
  }
  Json* node = params;
  size_t start = 0;
  while (true) {
    const size_t dot = key.find('.', start);
    const std::string part = key.substr(
        start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty()) {
      return absl::InvalidArgumentError(
          fmt::format("--set key '{}' has an empty part", key));
    }
    if (dot == std::string::npos) {
      (*node)[part] = value;
      return absl::OkStatus();
    }
    Json& child = (*node)[part];
    if (child.is_null()) child = Json::object();
    if (!child.is_object()) {
      return absl::InvalidArgumentError(fmt::format(
          "--set {}: '{}' is not an object", key, key.substr(0, dot)));
    }
    node = &child;
    start = dot + 1;
  }
}

absl::StatusOr<Json> ReadParamsFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError("cannot open --params file " + path);
  Json params = Json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (params.is_discarded() || !params.is_object()) {
    return absl::InvalidArgumentError(path + " is not a JSON object");
  }
  return params;
}

absl::Status JsonToParams(const Json& params,
                          google::protobuf::Message* message) {
  if (!params.is_object()) {
    return absl::InvalidArgumentError("params must be a JSON object");
  }
  return FillMessage(params, "", message);
}

namespace {

// One value of `field` (element `index` of a repeated one, else -1).
std::optional<Json> FieldValue(const google::protobuf::Message& m,
                               const FieldDescriptor& field, int index) {
  const auto* r = m.GetReflection();
  const bool rep = index >= 0;
  switch (field.cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
      return rep ? r->GetRepeatedDouble(m, &field, index)
                 : r->GetDouble(m, &field);
    case FieldDescriptor::CPPTYPE_FLOAT:
      return static_cast<double>(rep ? r->GetRepeatedFloat(m, &field, index)
                                     : r->GetFloat(m, &field));
    case FieldDescriptor::CPPTYPE_INT32:
      return rep ? r->GetRepeatedInt32(m, &field, index)
                 : r->GetInt32(m, &field);
    case FieldDescriptor::CPPTYPE_INT64:
      return rep ? r->GetRepeatedInt64(m, &field, index)
                 : r->GetInt64(m, &field);
    case FieldDescriptor::CPPTYPE_UINT32:
      return rep ? r->GetRepeatedUInt32(m, &field, index)
                 : r->GetUInt32(m, &field);
    case FieldDescriptor::CPPTYPE_UINT64:
      return rep ? r->GetRepeatedUInt64(m, &field, index)
                 : r->GetUInt64(m, &field);
    case FieldDescriptor::CPPTYPE_BOOL:
      return rep ? r->GetRepeatedBool(m, &field, index) : r->GetBool(m, &field);
    case FieldDescriptor::CPPTYPE_STRING:
      return rep ? r->GetRepeatedString(m, &field, index)
                 : r->GetString(m, &field);
    case FieldDescriptor::CPPTYPE_ENUM: {
      const std::string choice = EnumChoice(
          *field.enum_type(), rep ? r->GetRepeatedEnumValue(m, &field, index)
                                  : r->GetEnumValue(m, &field));
      if (choice.empty()) return std::nullopt;
      return choice;
    }
    case FieldDescriptor::CPPTYPE_MESSAGE: {
      const auto& sub = rep ? r->GetRepeatedMessage(m, &field, index)
                            : r->GetMessage(m, &field);
      if (IsVec3(field)) {
        // All three coordinates, also a zero one: a point reads whole.
        const auto* d = sub.GetDescriptor();
        const auto* sr = sub.GetReflection();
        return Json{{"x", sr->GetDouble(sub, d->FindFieldByName("x"))},
                    {"y", sr->GetDouble(sub, d->FindFieldByName("y"))},
                    {"z", sr->GetDouble(sub, d->FindFieldByName("z"))}};
      }
      return ParamsToJson(sub);
    }
  }
  return std::nullopt;
}

}  // namespace

Json ParamsToJson(const google::protobuf::Message& message) {
  Json out = Json::object();
  std::vector<const FieldDescriptor*> fields;
  // ListFields: exactly the fields that are set (proto3 presence).
  message.GetReflection()->ListFields(message, &fields);
  for (const FieldDescriptor* f : fields) {
    if (f->is_repeated()) {
      Json list = Json::array();
      const int n = message.GetReflection()->FieldSize(message, f);
      for (int i = 0; i < n; ++i) {
        if (auto v = FieldValue(message, *f, i)) list.push_back(*std::move(v));
      }
      out[f->name()] = std::move(list);
    } else if (auto v = FieldValue(message, *f, -1)) {
      out[f->name()] = *std::move(v);
    }
  }
  return out;
}

absl::Status BuildParams(const std::string& params_file,
                         const std::vector<std::string>& sets,
                         google::protobuf::Message* message) {
  Json params = Json::object();
  if (!params_file.empty()) {
    auto file = ReadParamsFile(params_file);
    if (!file.ok()) return file.status();
    params = *std::move(file);
  }
  std::set<std::string> seen;
  for (const auto& s : sets) {
    if (auto st = ApplySet(s, &params, &seen); !st.ok()) return st;
  }
  return JsonToParams(params, message);
}

absl::Status ParseLabels(const std::vector<std::string>& assignments,
                         std::map<std::string, std::string>* labels) {
  for (const auto& a : assignments) {
    const size_t eq = a.find('=');
    if (eq == std::string::npos || eq == 0) {
      return absl::InvalidArgumentError(
          fmt::format("--label takes key=value, got '{}'", a));
    }
    if (!labels->emplace(a.substr(0, eq), a.substr(eq + 1)).second) {
      return absl::InvalidArgumentError(
          fmt::format("--label {} given twice", a.substr(0, eq)));
    }
  }
  return absl::OkStatus();
}

std::optional<int> EnumFromChoice(const google::protobuf::EnumDescriptor& type,
                                  std::string_view choice) {
  std::string wanted = Lower(choice);
  for (char& c : wanted) {
    if (c == '-') c = '_';
  }
  const std::string prefix = EnumPrefix(type);
  for (int i = 0; i < type.value_count(); ++i) {
    const auto* v = type.value(i);
    if (v->number() == 0) continue;
    const std::string full = Lower(v->name());
    if (wanted == full) return v->number();
    if (v->name().starts_with(prefix) && wanted == full.substr(prefix.size())) {
      return v->number();
    }
  }
  return std::nullopt;
}

std::string EnumChoice(const google::protobuf::EnumDescriptor& type,
                       int value) {
  const auto* v = type.FindValueByNumber(value);
  if (v == nullptr) return "";
  const std::string prefix = EnumPrefix(type);
  if (!v->name().starts_with(prefix)) return Lower(v->name());
  return Lower(std::string_view(v->name()).substr(prefix.size()));
}

std::string EnumChoices(const google::protobuf::EnumDescriptor& type) {
  std::string out;
  for (int i = 0; i < type.value_count(); ++i) {
    const auto* v = type.value(i);
    if (v->number() == 0) continue;
    if (!out.empty()) out += ", ";
    out += EnumChoice(type, v->number());
  }
  return out;
}

}  // namespace vantage::cli
