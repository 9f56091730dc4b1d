#pragma once

// Reads every page of a List RPC (ListScenes, ListJobs): the page_token /
// next_page_token protocol in one place.

#include <grpcpp/support/status.h>

#include <string>

namespace vantage::cli {

// Calls `fetch(page_token, &response)` (each a unary call with its own
// deadline) from the first page until a response has an empty
// next_page_token, and `on_page(response)` after each. Returns the first
// failed call's status. A server that hands back the token it was given
// would loop forever: that is reported as INTERNAL.
template <typename Response, typename Fetch, typename OnPage>
grpc::Status ForEachPage(Fetch fetch, OnPage on_page) {
  std::string token;
  while (true) {
    Response response;
    const grpc::Status status = fetch(token, &response);
    if (!status.ok()) return status;
    on_page(response);
    if (response.next_page_token().empty()) return grpc::Status::OK;
    if (response.next_page_token() == token) {
      return grpc::Status(grpc::StatusCode::INTERNAL,
                          "the server repeated page token '" + token + "'");
    }
    token = response.next_page_token();
  }
}

}  // namespace vantage::cli
