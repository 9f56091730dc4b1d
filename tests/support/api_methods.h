#pragma once

// Every method of the public vantage.v1 services, "/package.Service/Method",
// read from the generated descriptors: the independent list that the role
// table (server/auth/roles.h) is checked against, by auth_test without a
// daemon and by security_test against a real one. A service missing from
// the descriptor pool (its generated code not linked) fails the caller's
// size check rather than passing silently.

#include <string>
#include <vector>

#include "google/protobuf/descriptor.h"

namespace vantage::testing {

inline std::vector<std::string> ApiMethods() {
  std::vector<std::string> out;
  for (const char* service :
       {"vantage.v1.SceneService", "vantage.v1.JobService",
        "vantage.v1.MissionService", "vantage.v1.ServerService"}) {
    const auto* d =
        google::protobuf::DescriptorPool::generated_pool()->FindServiceByName(
            service);
    for (int i = 0; d != nullptr && i < d->method_count(); ++i) {
      out.push_back("/" + d->full_name() + "/" + d->method(i)->name());
    }
  }
  return out;
}

}  // namespace vantage::testing
