#pragma once

// Parsing untrusted JSON into an nlohmann DOM without exceptions, with a
// nesting limit, and optionally with a CityJSON "vertices" array decoded
// into a compact vector instead of DOM nodes. Internal to core/io: include
// it only from .cc files (it pulls in nlohmann/json.hpp).

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/common/strings.h"

namespace vantage::io::internal {

using Json = nlohmann::json;

struct JsonParseOptions {
  // Deeper nesting is InvalidArgument. nlohmann's parser is iterative, but
  // anything that later walks a DOM recursively (ours, dump(), copies) is
  // not; real CityJSON and GeoJSON nest about a dozen levels.
  int max_depth = 128;
  // When non-null, the member "vertices" of the top-level object must be an
  // array of [x, y, z] numbers; it is decoded into *vertices (24 bytes a
  // vertex) and left out of the DOM, where each vertex would cost ~100
  // bytes of nodes and vectors. *vertices_seen tells whether it was there.
  std::vector<Eigen::Vector3d>* vertices = nullptr;
  bool* vertices_seen = nullptr;
  // JSON path of the top-level value in error messages about the vertices,
  // e.g. "" or "line 2.".
  std::string path;
};

// A SAX handler that builds the DOM itself (the way nlohmann's
// json_sax_dom_parser does), so it can stop at the depth limit and divert
// the vertices. Every callback returns false on the first error, which makes
// nlohmann's sax_parse stop and return false.
class JsonDomBuilder {
 public:
  JsonDomBuilder(std::string_view what, const JsonParseOptions& options)
      : what_(what), options_(options) {}

  Json& root() { return root_; }
  const absl::Status& status() const { return status_; }

  bool null() { return Value(Json(nullptr)); }
  bool boolean(bool v) { return Value(Json(v)); }
  bool number_integer(Json::number_integer_t v) {
    return InVertex() ? Coordinate(static_cast<double>(v)) : Value(Json(v));
  }
  bool number_unsigned(Json::number_unsigned_t v) {
    return InVertex() ? Coordinate(static_cast<double>(v)) : Value(Json(v));
  }
  bool number_float(Json::number_float_t v, const Json::string_t&) {
    return InVertex() ? Coordinate(v) : Value(Json(v));
  }
  bool string(Json::string_t& v) { return Value(Json(std::move(v))); }
  bool binary(Json::binary_t& v) { return Value(Json(std::move(v))); }

  bool start_object(std::size_t) {
    if (!Enter()) return false;
    return Open(Json::object());
  }
  bool key(Json::string_t& k) {
    // The member "vertices" of the top-level object, when it is diverted.
    if (options_.vertices != nullptr && stack_.size() == 1) {
      if (k == "vertices") {
        if (*options_.vertices_seen) {
          return Fail(
              StrCat(options_.path, "vertices: duplicate \"vertices\""));
        }
        *options_.vertices_seen = true;
        vertices_state_ = VerticesState::kExpectArray;
        return true;
      }
    }
    slot_ = &(*stack_.back())[std::move(k)];
    return true;
  }
  bool end_object() {
    --depth_;
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t) {
    if (!Enter()) return false;
    switch (vertices_state_) {
      case VerticesState::kExpectArray:
        vertices_state_ = VerticesState::kInArray;
        return true;
      case VerticesState::kInArray:
        vertices_state_ = VerticesState::kInVertex;
        coordinates_ = 0;
        return true;
      case VerticesState::kInVertex:
        return BadVertex();
      case VerticesState::kNone:
        break;
    }
    return Open(Json::array());
  }
  bool end_array() {
    --depth_;
    switch (vertices_state_) {
      case VerticesState::kInArray:
        vertices_state_ = VerticesState::kNone;
        return true;
      case VerticesState::kInVertex:
        if (coordinates_ != 3) return BadVertex();
        options_.vertices->push_back(vertex_);
        vertices_state_ = VerticesState::kInArray;
        return true;
      case VerticesState::kExpectArray:
      case VerticesState::kNone:
        break;
    }
    stack_.pop_back();
    return true;
  }
  bool parse_error(std::size_t position, const std::string&,
                   const nlohmann::json::exception& e) {
    // e.what() names the line and column too; the byte offset is what a
    // client can seek to in a binary upload.
    status_ = absl::InvalidArgumentError(StrCat("invalid JSON in ", what_,
                                                " at byte offset ", position,
                                                ": ", e.what()));
    return false;
  }

 private:
  enum class VerticesState { kNone, kExpectArray, kInArray, kInVertex };

  bool InVertex() const { return vertices_state_ == VerticesState::kInVertex; }

  bool Fail(std::string message) {
    status_ = absl::InvalidArgumentError(std::move(message));
    return false;
  }
  bool BadVertex() {
    return Fail(StrCat(options_.path, "vertices[", options_.vertices->size(),
                       "]: expected [x, y, z] numbers"));
  }
  bool Coordinate(double v) {
    if (coordinates_ >= 3) return BadVertex();
    vertex_[coordinates_++] = v;
    return true;
  }
  bool Enter() {
    if (++depth_ > options_.max_depth) {
      return Fail(StrCat("invalid JSON in ", what_, ": nested deeper than ",
                         options_.max_depth, " levels"));
    }
    return true;
  }
  // Where the next value goes: the root, the next element of the innermost
  // array, or the member named by the last key of the innermost object.
  Json* Slot() {
    if (stack_.empty()) return &root_;
    Json* top = stack_.back();
    if (top->is_array()) {
      top->get_ref<Json::array_t&>().emplace_back();
      return &top->get_ref<Json::array_t&>().back();
    }
    return slot_;
  }
  bool Value(Json v) {
    if (vertices_state_ != VerticesState::kNone) {
      // A scalar as the vertices array, an element or a coordinate that is
      // not a number.
      if (vertices_state_ == VerticesState::kExpectArray) {
        return Fail(StrCat(options_.path, "vertices: expected an array"));
      }
      return BadVertex();
    }
    *Slot() = std::move(v);
    return true;
  }
  bool Open(Json container) {
    if (vertices_state_ == VerticesState::kExpectArray) {
      return Fail(StrCat(options_.path, "vertices: expected an array"));
    }
    if (vertices_state_ != VerticesState::kNone) return BadVertex();
    Json* at = Slot();
    *at = std::move(container);
    // Elements of a std::vector / nodes of a std::map keep their address
    // while only the innermost container grows.
    stack_.push_back(at);
    return true;
  }

  std::string what_;
  JsonParseOptions options_;
  Json root_;
  std::vector<Json*> stack_;
  Json* slot_ = nullptr;
  int depth_ = 0;
  VerticesState vertices_state_ = VerticesState::kNone;
  Eigen::Vector3d vertex_ = Eigen::Vector3d::Zero();
  int coordinates_ = 0;
  absl::Status status_;
};

// Parses one JSON value filling all of `text`. InvalidArgument naming
// `what` and the byte offset for malformed JSON, numbers that overflow a
// double, or nesting beyond the limit; ResourceExhausted when memory runs
// out. Never throws.
inline absl::StatusOr<Json> ParseJson(std::string_view text,
                                      std::string_view what,
                                      const JsonParseOptions& options = {}) {
  bool vertices_seen = false;
  JsonParseOptions o = options;
  if (o.vertices != nullptr && o.vertices_seen == nullptr) {
    o.vertices_seen = &vertices_seen;
  }
  JsonDomBuilder builder(what, o);
  try {
    if (!Json::sax_parse(text.begin(), text.end(), &builder)) {
      if (builder.status().ok()) {
        return absl::InvalidArgumentError(StrCat("invalid JSON in ", what));
      }
      return builder.status();
    }
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(
        StrCat("invalid JSON in ", what, ": ", e.what()));
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError(
        StrCat("out of memory parsing JSON in ", what));
  }
  return std::move(builder.root());
}

// Type checks that name the JSON path of the offending value.
inline absl::Status Expect(bool ok, std::string_view where,
                           std::string_view what) {
  if (ok) return absl::OkStatus();
  return absl::InvalidArgumentError(StrCat(where, ": expected ", what));
}

}  // namespace vantage::io::internal
