#pragma once

// The one way the CLI makes a call: unary calls get the --timeout deadline;
// streams get no overall deadline (a large download may take longer than
// any fixed one) but an IdleWatchdog that cancels them when no message moved
// for --timeout.

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "clients/cli/context.h"
#include "clients/cli/output.h"

namespace vantage::cli {

template <typename Stub, typename Request, typename Response>
using UnaryMethod = grpc::Status (Stub::*)(grpc::ClientContext*, const Request&,
                                           Response*);

// One unary call with the --timeout deadline.
template <typename Stub, typename Request, typename Response>
grpc::Status CallUnary(const Context& ctx, Stub& stub,
                       UnaryMethod<Stub, Request, Response> method,
                       const Request& request, Response* response) {
  grpc::ClientContext call;
  call.set_deadline(std::chrono::system_clock::now() + ctx.timeout());
  return (stub.*method)(&call, request, response);
}

// A unary call as a whole command: reports a failure, prints the response
// as JSON with --json or with `print_text(response)` otherwise, and returns
// the exit code.
template <typename Stub, typename Request, typename Response,
          typename PrintText>
int RunUnary(Context& ctx, Stub& stub,
             UnaryMethod<Stub, Request, Response> method,
             const Request& request, PrintText print_text) {
  Response response;
  const grpc::Status status = CallUnary(ctx, stub, method, request, &response);
  if (!status.ok()) return ctx.Fail(status);
  if (ctx.json()) {
    PrintJson(response);
  } else {
    print_text(response);
  }
  return kExitOk;
}

// Cancels a streaming call when Touch() was not called for `idle`. Touch
// after every message read or written. Thread safe; the watchdog's thread
// ends with the object, which must outlive nothing but the call it guards.
class IdleWatchdog {
 public:
  IdleWatchdog(grpc::ClientContext* call, std::chrono::milliseconds idle);
  ~IdleWatchdog();
  IdleWatchdog(const IdleWatchdog&) = delete;
  IdleWatchdog& operator=(const IdleWatchdog&) = delete;

  void Touch();
  // Changes the limit from now on (e.g. longer while the server validates
  // an upload: that silence is work, not a stall).
  void SetIdle(std::chrono::milliseconds idle);
  bool fired() const;

  // The call's final status, with the CANCELLED of a watchdog cancel turned
  // into the DEADLINE_EXCEEDED it stands for.
  grpc::Status Explain(const grpc::Status& status) const;

 private:
  void Run();

  grpc::ClientContext* const call_;
  std::chrono::milliseconds idle_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::chrono::steady_clock::time_point last_;
  bool stop_ = false;
  bool fired_ = false;
  std::thread thread_;
};

}  // namespace vantage::cli
