#pragma once

#include <cstdint>
#include <istream>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace vantage::io {

// Reads text lines from a stream without ever holding more than one line
// (of at most `max_line_bytes`) plus a 64 KiB buffer, so a malformed file with
// a gigabyte-long line cannot exhaust memory. Accepts "\n" and "\r\n".
//
// Not thread safe; the stream must outlive the reader.
class LineReader {
 public:
  LineReader(std::istream& in, size_t max_line_bytes);

  // Next line without its terminator; std::nullopt-like end is signalled by
  // returning false. A line longer than the limit is an InvalidArgument error
  // that names the line number.
  absl::StatusOr<bool> Next(std::string_view* line);

  // 1-based number of the line Next() returned last.
  int64_t line_number() const { return line_number_; }
  // Byte offset of the start of that line in the stream.
  int64_t line_offset() const { return line_offset_; }

 private:
  bool Fill();

  std::istream& in_;
  size_t max_line_bytes_;
  std::string buffer_;
  size_t pos_ = 0;
  std::string line_;
  int64_t line_number_ = 0;
  int64_t line_offset_ = 0;
  int64_t consumed_ = 0;  // bytes of the stream before buffer_[0]
  bool eof_ = false;
};

}  // namespace vantage::io
