#include "clients/cli/download.h"

#include <cstdio>

namespace vantage::cli {

DownloadSink DownloadSink::ToStdout() { return DownloadSink(std::nullopt); }

absl::StatusOr<DownloadSink> DownloadSink::ToDirectory(
    const std::filesystem::path& dir) {
  auto file = AtomicFile::Create(dir);
  if (!file.ok()) return file.status();
  return DownloadSink(*std::move(file));
}

absl::Status DownloadSink::Write(std::string_view data) {
  bytes_ += static_cast<int64_t>(data.size());
  if (file_) return file_->Write(data);
  if (std::fwrite(data.data(), 1, data.size(), stdout) != data.size()) {
    return absl::InternalError("cannot write to stdout");
  }
  return absl::OkStatus();
}

absl::Status DownloadSink::Commit(const std::filesystem::path& path) {
  if (file_) return file_->Commit(path);
  if (std::fflush(stdout) != 0) {
    return absl::InternalError("cannot write to stdout");
  }
  return absl::OkStatus();
}

}  // namespace vantage::cli
