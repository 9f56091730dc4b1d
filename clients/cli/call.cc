#include "clients/cli/call.h"

#include <fmt/format.h>

namespace vantage::cli {

IdleWatchdog::IdleWatchdog(grpc::ClientContext* call,
                           std::chrono::milliseconds idle)
    : call_(call), idle_(idle), last_(std::chrono::steady_clock::now()) {
  thread_ = std::thread([this] { Run(); });
}

IdleWatchdog::~IdleWatchdog() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void IdleWatchdog::Touch() {
  std::lock_guard lock(mu_);
  last_ = std::chrono::steady_clock::now();
}

bool IdleWatchdog::fired() const {
  std::lock_guard lock(mu_);
  return fired_;
}

grpc::Status IdleWatchdog::Explain(const grpc::Status& status) const {
  if (!fired() || status.error_code() != grpc::StatusCode::CANCELLED) {
    return status;
  }
  return grpc::Status(
      grpc::StatusCode::DEADLINE_EXCEEDED,
      fmt::format("no data moved for {:g} s (--timeout)",
                  std::chrono::duration<double>(idle_).count()));
}

void IdleWatchdog::SetIdle(std::chrono::milliseconds idle) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    idle_ = idle;
    last_ = std::chrono::steady_clock::now();
  }
  cv_.notify_all();
}

void IdleWatchdog::Run() {
  std::unique_lock lock(mu_);
  while (!stop_) {
    const auto due = last_ + idle_;
    if (std::chrono::steady_clock::now() >= due) {
      fired_ = true;
      call_->TryCancel();
      return;
    }
    cv_.wait_until(lock, due, [this] { return stop_; });
  }
}

}  // namespace vantage::cli
