#pragma once

// Downloads (`job artifact`, `mission export`): chunks go to their
// destination as they arrive, never whole into memory, and the stream has
// an idle deadline instead of an overall one.

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "clients/cli/call.h"
#include "clients/cli/context.h"
#include "clients/cli/files.h"

namespace vantage::cli {

// stdout, or an AtomicFile in a directory that gets its name at Commit.
class DownloadSink {
 public:
  static DownloadSink ToStdout();
  static absl::StatusOr<DownloadSink> ToDirectory(
      const std::filesystem::path& dir);

  absl::Status Write(std::string_view data);
  // Renames the file to `path` (nothing for stdout but a flush).
  absl::Status Commit(const std::filesystem::path& path);
  int64_t bytes() const { return bytes_; }

 private:
  explicit DownloadSink(std::optional<AtomicFile> file)
      : file_(std::move(file)) {}

  std::optional<AtomicFile> file_;
  int64_t bytes_ = 0;
};

// Reads a server stream to its end: `start(&call)` opens it and returns the
// reader, `on_chunk(chunk)` takes each message; a failing on_chunk cancels
// the call. No deadline, but the call is cancelled after --timeout without a
// message. Reports a failure; returns the exit code.
template <typename Chunk, typename Start, typename OnChunk>
int ReadStream(const Context& ctx, Start start, OnChunk on_chunk) {
  grpc::ClientContext call;
  IdleWatchdog watchdog(&call, ctx.timeout());
  auto reader = start(&call);
  Chunk chunk;
  absl::Status local;
  while (reader->Read(&chunk)) {
    watchdog.Touch();
    local = on_chunk(chunk);
    if (!local.ok()) {
      call.TryCancel();
      break;
    }
  }
  const grpc::Status status = watchdog.Explain(reader->Finish());
  if (!local.ok()) return ctx.FailLocal(local);
  if (!status.ok()) return ctx.Fail(status);
  return kExitOk;
}

}  // namespace vantage::cli
