#pragma once

// Shared by the libFuzzer targets (docs/fuzzing.md): the server hands most
// uploads to the core readers as a file path (server/scene_ingest.cc reads
// the blob file), so a target writes the input bytes to one scratch file
// per process and calls the path-based reader, as IngestScene does.
//
// Thread safety: none (libFuzzer calls a target from one thread).

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace vantage::fuzz {

// The scratch file's path for this process, with `extension` (".las"):
// under $TMPDIR (default /tmp), named by the pid so that parallel jobs
// (-jobs=N) do not share one.
inline std::string ScratchPath(std::string_view extension) {
  const char* tmp = std::getenv("TMPDIR");
  std::string dir = (tmp != nullptr && *tmp != '\0') ? tmp : "/tmp";
  return dir + "/vantage-fuzz-" + std::to_string(::getpid()) +
         std::string(extension);
}

// Replaces the scratch file's contents with the input; aborts if it cannot
// (a full disk would otherwise look like a parser accepting nothing).
inline const std::string& WriteScratch(const uint8_t* data, size_t size,
                                       std::string_view extension) {
  static const std::string path = ScratchPath(extension);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  if (std::fclose(f) != 0) std::abort();
  return path;
}

inline std::string_view AsText(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

}  // namespace vantage::fuzz
