#pragma once

// What every command shares: the global flags, the channel to vantaged and
// the one way to report a failure.

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "clients/cli/errors.h"

namespace vantage::cli {

struct GlobalFlags {
  std::string server;
  // Whole objects as JSON on stdout, errors as one JSON object on stderr.
  bool json = false;
  // Deadline of a unary call, seconds; for streams the longest silence
  // (see IdleWatchdog), and in `job watch` how long to wait for a lost
  // server.
  double timeout_s = 60;
  // TLS (docs/security.md): --tls, the CA that signed the server's
  // certificate (default: the system's roots), and a client certificate
  // and key for mTLS.
  bool tls = false;
  std::string ca_file;
  std::string cert_file;
  std::string key_file;
  // Bearer token: --token, else --token-file, else env VANTAGE_TOKEN.
  std::string token;
  std::string token_file;
};

// A parsed command, run after the whole command line parsed. Returns the
// process exit code.
using Command = std::function<int()>;

// Not thread safe; one per process, used from the main thread.
class Context {
 public:
  GlobalFlags& mutable_flags() { return flags_; }
  const GlobalFlags& flags() const { return flags_; }
  bool json() const { return flags_.json; }
  std::chrono::milliseconds timeout() const;

  // The channel to --server, created on first use and shared by every stub.
  // With a token every call carries "authorization: Bearer <token>". A
  // flag error (unreadable PEM or token file) is reported once by
  // Prepare(); call it before the first channel().
  std::shared_ptr<grpc::Channel> channel();
  // Reads the TLS files and the token; InvalidArgument / NotFound with
  // what is wrong.
  absl::Status Prepare();

  // Print the error (text, or JSON with --json) on stderr and return the
  // exit code. Fail: a call's status (exit 1 or 3). FailLocal: the CLI's
  // own failure, e.g. an unreadable file (exit 1). Usage: a bad command
  // line (exit 64).
  int Fail(const grpc::Status& status) const;
  int FailLocal(const absl::Status& status) const;
  int Usage(std::string_view message) const;

  // A note for a human on stderr (skipped with --json, where stderr is
  // reserved for the error object).
  void Note(std::string_view text) const;

 private:
  int Report(const ErrorReport& report, int exit_code) const;

  GlobalFlags flags_;
  std::shared_ptr<grpc::ChannelCredentials> credentials_;
  std::string bearer_;  // the whole metadata value; empty: none
  std::shared_ptr<grpc::Channel> channel_;
};

}  // namespace vantage::cli
