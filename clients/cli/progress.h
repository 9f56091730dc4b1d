#pragma once

// A one-line transfer progress bar on stderr. Drawn only when stderr is a
// terminal and --json is off, so scripts and logs see nothing of it.

#include <chrono>
#include <cstdint>
#include <string>

namespace vantage::cli {

bool StderrIsTerminal();

class TransferProgress {
 public:
  // `total_bytes` 0: unknown (the bar shows bytes only).
  TransferProgress(std::string label, int64_t total_bytes, bool enabled);
  ~TransferProgress();
  TransferProgress(const TransferProgress&) = delete;
  TransferProgress& operator=(const TransferProgress&) = delete;

  void set_total(int64_t total_bytes) { total_ = total_bytes; }
  // Redraws at most ten times a second.
  void Update(int64_t done_bytes);
  // Clears the line; idempotent.
  void Done();

 private:
  void Draw();

  std::string label_;
  int64_t total_;
  int64_t done_ = 0;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace vantage::cli
