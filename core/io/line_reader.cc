#include "core/io/line_reader.h"

#include <algorithm>

#include "core/common/strings.h"

namespace vantage::io {

namespace {
constexpr size_t kBlockBytes = 64 * 1024;
}  // namespace

LineReader::LineReader(std::istream& in, size_t max_line_bytes)
    : in_(in), max_line_bytes_(max_line_bytes) {}

bool LineReader::Fill() {
  if (eof_) return false;
  consumed_ += static_cast<int64_t>(pos_);
  buffer_.erase(0, pos_);
  pos_ = 0;
  const size_t old = buffer_.size();
  buffer_.resize(old + kBlockBytes);
  in_.read(buffer_.data() + old, kBlockBytes);
  const auto got = static_cast<size_t>(in_.gcount());
  buffer_.resize(old + got);
  if (got == 0) eof_ = true;
  return got > 0;
}

absl::StatusOr<bool> LineReader::Next(std::string_view* line) {
  line_.clear();
  const int64_t start = consumed_ + static_cast<int64_t>(pos_);
  while (true) {
    if (pos_ >= buffer_.size() && !Fill()) {
      if (line_.empty()) return false;
      break;  // last line without a terminator
    }
    const auto begin = buffer_.begin() + static_cast<std::ptrdiff_t>(pos_);
    const auto nl = std::find(begin, buffer_.end(), '\n');
    const size_t n = static_cast<size_t>(nl - begin);
    if (line_.size() + n > max_line_bytes_ + 1) {
      return absl::InvalidArgumentError(
          StrCat("line ", line_number_ + 1, " (byte offset ", start,
                 ") is longer than ", max_line_bytes_, " bytes"));
    }
    line_.append(begin, nl);
    pos_ += n;
    if (nl != buffer_.end()) {
      ++pos_;  // skip '\n'
      break;
    }
  }
  if (!line_.empty() && line_.back() == '\r') line_.pop_back();
  if (line_.size() > max_line_bytes_) {
    return absl::InvalidArgumentError(
        StrCat("line ", line_number_ + 1, " (byte offset ", start,
               ") is longer than ", max_line_bytes_, " bytes"));
  }
  ++line_number_;
  line_offset_ = start;
  *line = line_;
  return true;
}

}  // namespace vantage::io
