#pragma once

// Small callback-API building blocks shared by the services.

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <functional>
#include <string>

#include "absl/status/statusor.h"
#include "server/convert.h"

namespace vantage::server {

// Finishes a unary call with `status` on the context's default reactor.
inline grpc::ServerUnaryReactor* FinishUnary(grpc::CallbackServerContext* ctx,
                                             const absl::Status& status) {
  auto* r = ctx->DefaultReactor();
  r->Finish(ToGrpc(status));
  return r;
}

// Streams a byte string as `Chunk` messages (a `bytes data` field) of at
// most 256 KiB; `decorate_first` fills the first chunk's other fields (media
// type, file name). An error status finishes the stream at once. Deletes
// itself when done.
template <typename Chunk>
class BytesWriteReactor final : public grpc::ServerWriteReactor<Chunk> {
 public:
  BytesWriteReactor(absl::StatusOr<std::string> data,
                    std::function<void(Chunk*)> decorate_first)
      : decorate_first_(std::move(decorate_first)) {
    if (!data.ok()) {
      this->Finish(ToGrpc(data.status()));
      return;
    }
    data_ = std::move(*data);
    Next();
  }
  void OnWriteDone(bool ok) override {
    if (!ok) {
      this->Finish(grpc::Status(grpc::StatusCode::CANCELLED, "stream closed"));
      return;
    }
    Next();
  }
  void OnDone() override { delete this; }

 private:
  static constexpr size_t kChunkBytes = 256 * 1024;

  void Next() {
    if (!first_ && offset_ >= data_.size()) {
      this->Finish(grpc::Status::OK);
      return;
    }
    chunk_.Clear();
    if (first_ && decorate_first_) decorate_first_(&chunk_);
    first_ = false;
    const size_t n = std::min(kChunkBytes, data_.size() - offset_);
    chunk_.set_data(data_.substr(offset_, n));
    offset_ += n;
    this->StartWrite(&chunk_);
  }

  std::string data_;
  std::function<void(Chunk*)> decorate_first_;
  size_t offset_ = 0;
  bool first_ = true;
  Chunk chunk_;
};

}  // namespace vantage::server
