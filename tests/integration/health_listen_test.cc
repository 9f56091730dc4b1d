// vantaged --health-listen: grpc.health.v1 alone, in plaintext, on a port
// of its own (deploy/k8s probes it: Kubernetes gRPC probes speak no TLS).

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

// A loopback port nobody listens on right now.
int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    ::close(fd);
    return 0;
  }
  ::close(fd);
  return ntohs(a.sin_port);
}

TEST(HealthListen, ServesOnlyHealthInPlaintextOnItsOwnPort) {
  TempDir dir;
  const int port = FreePort();
  ASSERT_GT(port, 0);
  const std::string addr = "127.0.0.1:" + std::to_string(port);
  Daemon daemon(dir.File("data"), {"--health-listen", addr});
  ASSERT_TRUE(daemon.Start()) << daemon.Log();
  auto channel = grpc::CreateChannel(addr, grpc::InsecureChannelCredentials());

  auto health = grpc::health::v1::Health::NewStub(channel);
  grpc::health::v1::HealthCheckRequest req;
  grpc::health::v1::HealthCheckResponse resp;
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  const grpc::Status s = health->Check(&ctx, req, &resp);
  ASSERT_TRUE(s.ok()) << s.error_message() << "\n" << daemon.Log();
  EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::SERVING);

  // No API on the health port.
  Client api(channel);
  v1::Job job;
  EXPECT_EQ(api.GetJob("job-x", &job).error_code(),
            grpc::StatusCode::UNIMPLEMENTED);
  EXPECT_EQ(daemon.Terminate(), 0) << daemon.Log();
}

TEST(HealthListen, RefusesToStartWhenThePortIsTaken) {
  // A listener without SO_REUSEPORT (gRPC sets it, so another gRPC server
  // would share the port instead of failing).
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(fd, 1), 0);
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
  TempDir dir;
  Daemon daemon(
      dir.File("data"),
      {"--health-listen", "127.0.0.1:" + std::to_string(ntohs(a.sin_port))});
  EXPECT_FALSE(daemon.Start());
  EXPECT_NE(daemon.Log().find("cannot serve health"), std::string::npos)
      << daemon.Log();
  ::close(fd);
}

}  // namespace
}  // namespace vantage::testing
