#include "clients/cli/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>

#include "clients/cli/output.h"

namespace vantage::cli {

bool StderrIsTerminal() { return ::isatty(STDERR_FILENO) == 1; }

TransferProgress::TransferProgress(std::string label, int64_t total_bytes,
                                   bool enabled)
    : label_(std::move(label)), total_(total_bytes), enabled_(enabled) {}

TransferProgress::~TransferProgress() { Done(); }

void TransferProgress::Update(int64_t done_bytes) {
  done_ = done_bytes;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && now - last_draw_ < std::chrono::milliseconds(100) &&
      done_ != total_) {
    return;
  }
  last_draw_ = now;
  Draw();
}

void TransferProgress::Draw() {
  constexpr int kWidth = 30;
  if (total_ > 0) {
    const double f = std::clamp(
        static_cast<double>(done_) / static_cast<double>(total_), 0.0, 1.0);
    std::string bar(static_cast<size_t>(f * kWidth + 0.5), '#');
    bar.resize(kWidth, '.');
    fmt::print(stderr, "\r\033[K{} [{}] {:3.0f}% {} / {}", label_, bar, 100 * f,
               HumanBytes(static_cast<double>(done_)),
               HumanBytes(static_cast<double>(total_)));
  } else {
    fmt::print(stderr, "\r\033[K{} {}", label_,
               HumanBytes(static_cast<double>(done_)));
  }
  std::fflush(stderr);
  drawn_ = true;
}

void TransferProgress::Done() {
  if (!drawn_) return;
  fmt::print(stderr, "\r\033[K");
  std::fflush(stderr);
  drawn_ = false;
}

}  // namespace vantage::cli
