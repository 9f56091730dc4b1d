// TLS, mTLS, bearer tokens (static and JWT), roles, quotas, the audit log
// and the loopback rule against a real vantaged (docs/security.md). The
// CA, server and client certificates and the JWT key are generated with
// the openssl CLI into a temp dir once for the suite: no key is committed.

#include <fcntl.h>
#include <gmock/gmock.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/support/client_interceptor.h>
#include <gtest/gtest.h>
#include <jwt.h>
#include <sys/file.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <set>

#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "tests/integration/cli_runner.h"
#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/support/api_methods.h"
#include "tests/support/http_client.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// Runs a shell command; its exit code.
int Sh(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

void WriteFile(const std::string& path, const std::string& data) {
  std::ofstream(path, std::ios::binary) << data;
}

int64_t Now() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Everything the suite's daemons and clients need, made once.
struct Material {
  // Shared by the suite's test processes (ctest runs each test alone):
  // made once per build tree under a lock, remade when older than 12 h
  // (the certificates are valid for 2 days).
  struct Dir {
    std::string path;
    std::string File(const std::string& name) const {
      return path + "/" + name;
    }
  };
  std::unique_ptr<Dir> dir;
  std::string ca, server_cert, server_key, client_cert, client_key;
  std::string rogue_cert, rogue_key;  // signed by another CA
  std::string jwt_private, jwt_public, jwt_other_private;
  std::string tokens_file;
  std::map<std::string, std::string> secret;  // role name -> secret
};

Material* g_material = nullptr;

std::string MakeMaterial(const std::string& d);

std::string OpenSslMaterial(Material* m) {
  m->dir = std::make_unique<Material::Dir>();
  m->dir->path = SECURITY_MATERIAL_DIR;
  const std::string d = m->dir->path;
  const int lock = ::open((d + ".lock").c_str(), O_CREAT | O_RDWR, 0600);
  if (lock < 0 || ::flock(lock, LOCK_EX) != 0) return "cannot lock " + d;
  std::error_code ec;
  const auto done = std::filesystem::path(d) / "done";
  const bool fresh = std::filesystem::exists(done, ec) &&
                     std::filesystem::last_write_time(done, ec) >
                         std::filesystem::file_time_type::clock::now() -
                             std::chrono::hours(12);
  std::string err;
  if (!fresh) {
    std::filesystem::remove_all(d, ec);
    std::filesystem::create_directories(d, ec);
    err = MakeMaterial(d);
    if (err.empty()) WriteFile(d + "/done", "ok\n");
  }
  ::flock(lock, LOCK_UN);
  ::close(lock);
  if (!err.empty()) return err;
  m->ca = ReadFile(d + "/ca.pem");
  m->server_cert = d + "/server.pem";
  m->server_key = d + "/server.key";
  m->client_cert = ReadFile(d + "/client.pem");
  m->client_key = ReadFile(d + "/client.key");
  m->rogue_cert = ReadFile(d + "/rogue.pem");
  m->rogue_key = ReadFile(d + "/rogue.key");
  m->jwt_private = ReadFile(d + "/jwt.key");
  m->jwt_public = d + "/jwt.pub";
  m->jwt_other_private = ReadFile(d + "/jwt-other.key");
  m->tokens_file = d + "/tokens";
  for (const char* role : {"viewer", "operator", "admin"}) {
    m->secret[role] = std::string("secret-of-the-") + role + "-0123";
  }
  m->secret["operator2"] = "secret-of-operator-two-0123";
  return "";
}

// The CA, certificates, JWT keys and tokens file, into `d`.
std::string MakeMaterial(const std::string& d) {
  const std::string ec =
      " -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes ";
  WriteFile(d + "/server.ext",
            "subjectAltName=DNS:localhost,IP:127.0.0.1\n"
            "extendedKeyUsage=serverAuth\n");
  WriteFile(d + "/client.ext", "extendedKeyUsage=clientAuth\n");
  const std::string q = " >>" + d + "/openssl.log 2>&1";
  const std::string cmds[] = {
      "openssl req -x509" + ec + "-keyout " + d + "/ca.key -out " + d +
          "/ca.pem -days 2 -subj /CN=vantage-test-ca" +
          " -addext basicConstraints=critical,CA:TRUE"
          " -addext keyUsage=critical,keyCertSign,cRLSign" +
          q,
      "openssl req -x509" + ec + "-keyout " + d + "/rogue-ca.key -out " + d +
          "/rogue-ca.pem -days 2 -subj /CN=rogue-ca" +
          " -addext basicConstraints=critical,CA:TRUE"
          " -addext keyUsage=critical,keyCertSign,cRLSign" +
          q,
      "openssl req" + ec + "-keyout " + d + "/server.key -out " + d +
          "/server.csr -subj /CN=localhost" + q,
      "openssl x509 -req -in " + d + "/server.csr -CA " + d +
          "/ca.pem -CAkey " + d + "/ca.key -CAcreateserial -days 2 -extfile " +
          d + "/server.ext -out " + d + "/server.pem" + q,
      "openssl req" + ec + "-keyout " + d + "/client.key -out " + d +
          "/client.csr -subj /CN=robot-1" + q,
      "openssl x509 -req -in " + d + "/client.csr -CA " + d +
          "/ca.pem -CAkey " + d + "/ca.key -CAcreateserial -days 2 -extfile " +
          d + "/client.ext -out " + d + "/client.pem" + q,
      "openssl req" + ec + "-keyout " + d + "/rogue.key -out " + d +
          "/rogue.csr -subj /CN=robot-1" + q,
      "openssl x509 -req -in " + d + "/rogue.csr -CA " + d +
          "/rogue-ca.pem -CAkey " + d +
          "/rogue-ca.key -CAcreateserial -days 2 -extfile " + d +
          "/client.ext -out " + d + "/rogue.pem" + q,
      "openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out " +
          d + "/jwt.key" + q,
      "openssl pkey -in " + d + "/jwt.key -pubout -out " + d + "/jwt.pub" + q,
      "openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out " +
          d + "/jwt-other.key" + q,
  };
  for (const std::string& c : cmds) {
    if (Sh(c) != 0) return "failed: " + c + "\n" + ReadFile(d + "/openssl.log");
  }
  // The tokens file, made with vantaged's own helper.
  const std::string tokens = d + "/tokens";
  const std::pair<const char*, const char*> lines[] = {
      {"viewer-user viewer", "secret-of-the-viewer-0123"},
      {"operator-user operator", "secret-of-the-operator-0123"},
      {"admin-user admin", "secret-of-the-admin-0123"},
      {"operator2-user operator", "secret-of-operator-two-0123"}};
  for (const auto& [who, secret] : lines) {
    if (Sh(std::string("printf '%s' '") + secret + "' | " + VANTAGED_PATH +
           " hash-token --secret-stdin " + who + " >> " + tokens) != 0) {
      return "hash-token failed";
    }
  }
  return "";
}

class BearerInterceptor : public grpc::experimental::Interceptor {
 public:
  explicit BearerInterceptor(std::string v) : v_(std::move(v)) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* m) override {
    if (m->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::
                PRE_SEND_INITIAL_METADATA)) {
      m->GetSendInitialMetadata()->emplace("authorization", v_);
    }
    m->Proceed();
  }

 private:
  std::string v_;
};

class BearerFactory
    : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit BearerFactory(std::string v) : v_(std::move(v)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new BearerInterceptor(v_);
  }

 private:
  std::string v_;
};

// A channel to `address` whose every call carries `token` (none if empty).
std::shared_ptr<grpc::Channel> TokenChannel(
    const std::string& address, const std::string& token,
    std::shared_ptr<grpc::ChannelCredentials> creds = nullptr) {
  std::vector<
      std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>>
      interceptors;
  if (!token.empty()) {
    interceptors.push_back(std::make_unique<BearerFactory>("Bearer " + token));
  }
  grpc::ChannelArguments args;
  // A fresh connection per channel (no subchannel sharing between tests
  // with different client certificates).
  args.SetInt("grpc.use_local_subchannel_pool", 1);
  return grpc::experimental::CreateCustomChannelWithInterceptors(
      address, creds ? creds : grpc::InsecureChannelCredentials(), args,
      std::move(interceptors));
}

std::shared_ptr<grpc::ChannelCredentials> Tls(const std::string& cert = "",
                                              const std::string& key = "") {
  grpc::SslCredentialsOptions o;
  o.pem_root_certs = g_material->ca;
  o.pem_cert_chain = cert;
  o.pem_private_key = key;
  return grpc::SslCredentials(o);
}

// One call of any method with an empty request message, by its full name:
// the final status (what the role table decides, or the handler's answer
// to an empty request).
grpc::Status CallAny(const std::shared_ptr<grpc::Channel>& channel,
                     const std::string& method) {
  grpc::GenericStub stub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  grpc::CompletionQueue cq;
  auto call = stub.PrepareCall(&ctx, method, &cq);
  void* tag = nullptr;
  bool ok = false;
  const auto wait = [&] { return cq.Next(&tag, &ok) && ok; };
  call->StartCall(reinterpret_cast<void*>(1));
  wait();
  grpc::Slice empty;
  grpc::ByteBuffer msg(&empty, 1);
  call->Write(msg, reinterpret_cast<void*>(2));
  wait();
  call->WritesDone(reinterpret_cast<void*>(3));
  wait();
  grpc::ByteBuffer in;
  for (int i = 0; i < 100; ++i) {
    call->Read(&in, reinterpret_cast<void*>(4));
    if (!wait()) break;
  }
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(5));
  wait();
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  return status;
}

bool Refused(const grpc::Status& s) {
  return s.error_code() == grpc::StatusCode::UNAUTHENTICATED ||
         s.error_code() == grpc::StatusCode::PERMISSION_DENIED;
}

// 0 viewer, 1 operator, 2 admin: what issue 10 gives each role.
int Needs(const std::string& method) {
  static const std::set<std::string> kOperator = {
      "/vantage.v1.SceneService/UploadScene",
      "/vantage.v1.JobService/SubmitJob", "/vantage.v1.JobService/CancelJob"};
  static const std::set<std::string> kAdmin = {
      "/vantage.v1.SceneService/DeleteScene",
      "/vantage.v1.JobService/DeleteJob",
      "/vantage.v1.ServerService/GetServerInfo"};
  return kAdmin.count(method) ? 2 : kOperator.count(method) ? 1 : 0;
}

class SecurityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    g_material = new Material();
    const std::string err = OpenSslMaterial(g_material);
    if (!err.empty()) {
      std::cerr << err << "\n";
      std::abort();
    }
  }
  static void TearDownTestSuite() {
    delete g_material;
    g_material = nullptr;
  }
  void TearDown() override {
    if (HasFailure() && daemon_)
      std::cerr << "--- vantaged log ---\n" << daemon_->Log();
  }
  // A daemon on loopback with the suite's tokens file (auth on).
  void StartDaemon(std::vector<std::string> args,
                   std::shared_ptr<grpc::ChannelCredentials> probe = nullptr) {
    args.insert(args.begin(), {"--tokens-file", M().tokens_file});
    daemon_ = std::make_unique<Daemon>(dir_.File("data"), std::move(args));
    if (probe) daemon_->set_credentials(probe);
    ASSERT_TRUE(daemon_->Start()) << daemon_->Log();
  }
  static Material& M() { return *g_material; }
  std::shared_ptr<grpc::Channel> As(
      const std::string& role,
      std::shared_ptr<grpc::ChannelCredentials> creds = nullptr) {
    return TokenChannel(daemon_->address(),
                        role.empty() ? "" : M().secret.at(role), creds);
  }
  std::string Upload(Client& c, const std::string& csv, grpc::Status* st) {
    v1::Scene s;
    *st = c.Upload(csv, v1::SCENE_KIND_WAYPOINTS, "EPSG:28992", "w.csv", &s);
    return s.id();
  }

  TempDir dir_;
  std::unique_ptr<Daemon> daemon_;
};

TEST_F(SecurityTest, TlsHandshakeWorksAndPlaintextToTheTlsPortFails) {
  StartDaemon({"--tls-cert", M().server_cert, "--tls-key", M().server_key},
              Tls());
  v1::ServerInfo info;
  EXPECT_TRUE(Client(As("admin", Tls())).ServerInfo(&info).ok());
  EXPECT_FALSE(info.version().empty());
  const grpc::Status plain = Client(As("admin")).ServerInfo(&info);
  EXPECT_EQ(plain.error_code(), grpc::StatusCode::UNAVAILABLE)
      << plain.error_message();
  // A client that does not trust the CA fails the handshake.
  grpc::SslCredentialsOptions other;
  other.pem_root_certs = ReadFile(M().dir->File("rogue-ca.pem"));
  EXPECT_EQ(Client(As("admin", grpc::SslCredentials(other)))
                .ServerInfo(&info)
                .error_code(),
            grpc::StatusCode::UNAVAILABLE);
}

TEST_F(SecurityTest, MutualTlsRefusesClientsWithoutOrWithAWrongCertificate) {
  StartDaemon({"--tls-cert", M().server_cert, "--tls-key", M().server_key,
               "--tls-client-ca", M().dir->File("ca.pem"), "--tls-client-role",
               "viewer"},
              Tls(M().client_cert, M().client_key));
  v1::ServerInfo info;
  const auto no_cert = Client(As("admin", Tls())).ServerInfo(&info);
  EXPECT_EQ(no_cert.error_code(), grpc::StatusCode::UNAVAILABLE);
  const auto rogue =
      Client(As("admin", Tls(M().rogue_cert, M().rogue_key))).ServerInfo(&info);
  EXPECT_EQ(rogue.error_code(), grpc::StatusCode::UNAVAILABLE);
  // A good certificate with a token: the token's principal and role.
  EXPECT_TRUE(Client(As("admin", Tls(M().client_cert, M().client_key)))
                  .ServerInfo(&info)
                  .ok());
  // The certificate alone: principal cn:robot-1 with --tls-client-role.
  auto cert_only = TokenChannel(daemon_->address(), "",
                                Tls(M().client_cert, M().client_key));
  EXPECT_FALSE(Refused(CallAny(cert_only, "/vantage.v1.JobService/ListJobs")));
  const auto submit = CallAny(cert_only, "/vantage.v1.JobService/SubmitJob");
  EXPECT_EQ(submit.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_THAT(submit.error_message(), HasSubstr("cn:robot-1 has role viewer"));
}

// --- the REST face over HTTPS (docs/rest.md): the same certificate rules
// and the same principal and role as the gRPC port ---

// The port vantaged wrote to `file`.
int ReadPortFile(const std::string& file) {
  std::ifstream in(file);
  int port = 0;
  in >> port;
  return port;
}

TEST_F(SecurityTest, HttpsClientCertificateIsTheGrpcPrincipalWithItsRole) {
  StartDaemon({"--workers", "0", "--tls-cert", M().server_cert, "--tls-key",
               M().server_key, "--tls-client-ca", M().dir->File("ca.pem"),
               "--tls-client-role", "viewer", "--http-listen", "127.0.0.1:0",
               "--http-port-file", dir_.File("http.port")},
              Tls(M().client_cert, M().client_key));
  const int port = ReadPortFile(dir_.File("http.port"));
  ASSERT_GT(port, 0);
  const HttpsOptions robot{M().ca, M().client_cert, M().client_key};
  const std::string csv = RandomWaypointsCsv(5, 1);
  const auto upload = [&](const HttpClient& c,
                          std::map<std::string, std::string> h = {}) {
    h["Content-Type"] = "text/csv";
    return c.Request("POST", "/scenes?kind=waypoints&crs=EPSG:28992", csv, h);
  };
  // The certificate alone: cn:robot-1, a viewer: reads, and a 403 for an
  // operator's upload in the words of the gRPC port.
  const HttpClient cert_only(port, "", robot);
  const auto list = cert_only.Get("/jobs");
  EXPECT_EQ(list.status, 200) << list.body << list.error;
  const auto refused = upload(cert_only);
  EXPECT_EQ(refused.status, 403) << refused.body << refused.error;
  EXPECT_THAT(refused.body, HasSubstr("cn:robot-1 has role viewer"));
  const auto grpc_refused =
      CallAny(TokenChannel(daemon_->address(), "",
                           Tls(M().client_cert, M().client_key)),
              "/vantage.v1.SceneService/UploadScene");
  EXPECT_EQ(grpc_refused.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_THAT(grpc_refused.error_message(),
              HasSubstr("cn:robot-1 has role viewer"));
  // With a token too: the token's principal and role.
  const auto ok = upload(HttpClient(port, M().secret.at("operator"), robot));
  EXPECT_EQ(ok.status, 201) << ok.body << ok.error;
  // A wrong token is not rescued by the certificate.
  EXPECT_EQ(HttpClient(port, "not-a-token", robot).Get("/jobs").status, 401);
  // No certificate, or one another CA signed: the handshake is refused,
  // token or not, as on the gRPC port.
  for (const HttpsOptions& bad :
       {HttpsOptions{M().ca, "", ""},
        HttpsOptions{M().ca, M().rogue_cert, M().rogue_key}}) {
    for (const std::string& token : {std::string(), M().secret.at("admin")}) {
      const auto r = HttpClient(port, token, bad).Get("/jobs");
      EXPECT_EQ(r.status, 0) << r.body;
      EXPECT_FALSE(r.error.empty());
    }
  }
  EXPECT_EQ(HttpClient(port).Get("/jobs").status, 0);  // plain HTTP
  // Forged gateway metadata from an HTTPS client is not passed on, and from
  // a gRPC client it lacks the process' secret: cn:robot-1 either way.
  const std::map<std::string, std::string> forged = {
      {"x-vantage-http-client-cn-bin", "admin-bot"},
      {"x-vantage-gateway-secret", std::string(64, '0')},
      {"x-vantage-http-peer", "ipv4:203.0.113.9:1"}};
  const auto forged_http = upload(cert_only, forged);
  EXPECT_EQ(forged_http.status, 403) << forged_http.body;
  EXPECT_THAT(forged_http.body, HasSubstr("cn:robot-1 has role viewer"));
  {
    auto stub = v1::JobService::NewStub(TokenChannel(
        daemon_->address(), "", Tls(M().client_cert, M().client_key)));
    grpc::ClientContext ctx;
    for (const auto& [k, v] : forged) ctx.AddMetadata(k, v);
    v1::SubmitJobRequest req;
    v1::SubmitJobResponse resp;
    const auto st = stub->SubmitJob(&ctx, req, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::PERMISSION_DENIED);
    EXPECT_THAT(st.error_message(), HasSubstr("cn:robot-1 has role viewer"));
  }
  ASSERT_EQ(daemon_->Terminate(), 0);
  const std::string log = daemon_->Log();
  EXPECT_THAT(log, HasSubstr("peer=http:ipv4:127.0.0.1:"));
  EXPECT_THAT(log, HasSubstr("principal=cn:robot-1 "
                             "method=/vantage.v1.SceneService/UploadScene "
                             "outcome=PERMISSION_DENIED"));
  EXPECT_THAT(log, HasSubstr("principal=operator-user "
                             "method=/vantage.v1.SceneService/UploadScene "
                             "outcome=OK"));
  EXPECT_THAT(log, Not(HasSubstr("admin-bot")));
  EXPECT_THAT(log, Not(HasSubstr("203.0.113.9")));
}

TEST_F(SecurityTest, HttpsCertificateRoleFollowsTheFlagAndNeedsTheClientCa) {
  // --tls-client-role operator: the certificate alone uploads; deleting
  // (admin) is refused.
  StartDaemon({"--workers", "0", "--tls-cert", M().server_cert, "--tls-key",
               M().server_key, "--tls-client-ca", M().dir->File("ca.pem"),
               "--tls-client-role", "operator", "--http-listen", "127.0.0.1:0",
               "--http-port-file", dir_.File("http.port")},
              Tls(M().client_cert, M().client_key));
  const HttpsOptions robot{M().ca, M().client_cert, M().client_key};
  {
    const HttpClient c(ReadPortFile(dir_.File("http.port")), "", robot);
    const auto up =
        c.Request("POST", "/scenes?kind=waypoints&crs=EPSG:28992",
                  RandomWaypointsCsv(5, 2), {{"Content-Type", "text/csv"}});
    ASSERT_EQ(up.status, 201) << up.body << up.error;
    const auto del = c.Request("DELETE", up.Header("location"));
    EXPECT_EQ(del.status, 403) << del.body;
    EXPECT_THAT(del.body, HasSubstr("cn:robot-1 has role operator"));
  }
  ASSERT_EQ(daemon_->Terminate(), 0);
  // Without --tls-client-role a verified certificate is not a credential:
  // 401, as UNAUTHENTICATED over gRPC.
  std::filesystem::remove(dir_.File("http.port"));
  StartDaemon({"--workers", "0", "--tls-cert", M().server_cert, "--tls-key",
               M().server_key, "--tls-client-ca", M().dir->File("ca.pem"),
               "--http-listen", "127.0.0.1:0", "--http-port-file",
               dir_.File("http.port")},
              Tls(M().client_cert, M().client_key));
  {
    const int port = ReadPortFile(dir_.File("http.port"));
    const auto none = HttpClient(port, "", robot).Get("/jobs");
    EXPECT_EQ(none.status, 401) << none.body << none.error;
    EXPECT_EQ(
        HttpClient(port, M().secret.at("viewer"), robot).Get("/jobs").status,
        200);
  }
  ASSERT_EQ(daemon_->Terminate(), 0);
  // HTTPS without a client CA: no certificate is asked for; no token: 401.
  std::filesystem::remove(dir_.File("http.port"));
  StartDaemon({"--workers", "0", "--tls-cert", M().server_cert, "--tls-key",
               M().server_key, "--http-listen", "127.0.0.1:0",
               "--http-port-file", dir_.File("http.port")},
              Tls());
  const int port = ReadPortFile(dir_.File("http.port"));
  EXPECT_EQ(HttpClient(port, "", robot).Get("/jobs").status, 401);
  EXPECT_EQ(
      HttpClient(port, "", HttpsOptions{M().ca, "", ""}).Get("/jobs").status,
      401);
  EXPECT_EQ(
      HttpClient(port, M().secret.at("viewer"), HttpsOptions{M().ca, "", ""})
          .Get("/jobs")
          .status,
      200);
}

TEST_F(SecurityTest, EachRoleGetsExactlyItsRpcs) {
  StartDaemon({"--workers", "0"});
  const auto methods = ApiMethods();
  ASSERT_GE(methods.size(), 15u);
  const std::vector<std::string> roles = {"viewer", "operator", "admin"};
  for (const std::string& m : methods) {
    const grpc::Status anon = CallAny(As(""), m);
    EXPECT_EQ(anon.error_code(), grpc::StatusCode::UNAUTHENTICATED)
        << m << ": " << anon.error_message();
    for (int r = 0; r < 3; ++r) {
      const grpc::Status st = CallAny(As(roles[r]), m);
      if (r >= Needs(m)) {
        EXPECT_FALSE(Refused(st))
            << roles[r] << " " << m << ": " << st.error_message();
      } else {
        EXPECT_EQ(st.error_code(), grpc::StatusCode::PERMISSION_DENIED)
            << roles[r] << " " << m << ": " << st.error_message();
      }
    }
  }
  // Health stays open; a method the server does not have is not served.
  grpc::health::v1::HealthCheckRequest hreq;
  grpc::health::v1::HealthCheckResponse hresp;
  grpc::ClientContext hctx;
  EXPECT_TRUE(grpc::health::v1::Health::NewStub(As(""))
                  ->Check(&hctx, hreq, &hresp)
                  .ok());
  // A method the server does not have (and so not in the table) fails.
  EXPECT_FALSE(
      CallAny(As("admin"), "/vantage.v1.JobService/NoSuchMethod").ok());
  // Reflection is not served without --reflection.
  EXPECT_EQ(CallAny(As("admin"),
                    "/grpc.reflection.v1alpha.ServerReflection/"
                    "ServerReflectionInfo")
                .error_code(),
            grpc::StatusCode::UNIMPLEMENTED);
}

TEST_F(SecurityTest, ReflectionWithTheFlagNeedsAViewer) {
  StartDaemon({"--workers", "0", "--reflection"});
  namespace rv = ::grpc::reflection::v1alpha;
  const auto list = [&](const std::string& role) {
    auto stub = rv::ServerReflection::NewStub(As(role));
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::seconds(10));
    auto stream = stub->ServerReflectionInfo(&ctx);
    rv::ServerReflectionRequest req;
    req.set_list_services("");
    stream->Write(req);
    rv::ServerReflectionResponse resp;
    const bool got = stream->Read(&resp) && resp.has_list_services_response();
    stream->WritesDone();
    const grpc::Status st = stream->Finish();
    return got && st.ok();
  };
  EXPECT_TRUE(list("viewer"));
  EXPECT_FALSE(list(""));
}

TEST_F(SecurityTest,
       HashedStaticTokenIsAcceptedAWrongSecretIsNotAndNothingLeaks) {
  StartDaemon({"--workers", "0"});
  v1::ServerInfo info;
  EXPECT_TRUE(Client(As("admin")).ServerInfo(&info).ok());
  for (const std::string& wrong :
       {M().secret["admin"] + "x", M().secret["admin"].substr(1),
        std::string("secret-of-the-admin-0124")}) {
    const auto st =
        Client(TokenChannel(daemon_->address(), wrong)).ServerInfo(&info);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAUTHENTICATED) << wrong;
  }
  // A mutating call is audited once with peer, principal, method, outcome.
  Client op(As("operator"));
  grpc::Status st;
  const std::string scene = Upload(op, RandomWaypointsCsv(5, 1), &st);
  ASSERT_TRUE(st.ok()) << st.error_message();
  const auto del = Client(As("viewer")).Delete(scene);
  EXPECT_EQ(del.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  ASSERT_TRUE(daemon_->Terminate() == 0);
  const std::string log = daemon_->Log();
  for (const auto& [role, secret] : M().secret) {
    EXPECT_THAT(log, Not(HasSubstr(secret)))
        << "token of " << role << " logged";
  }
  EXPECT_THAT(log, Not(HasSubstr("Bearer")));
  const std::string upload_audit =
      "principal=operator-user method=/vantage.v1.SceneService/UploadScene "
      "outcome=OK";
  EXPECT_THAT(log, HasSubstr(upload_audit));
  EXPECT_EQ(log.find(upload_audit), log.rfind(upload_audit)) << "twice";
  EXPECT_THAT(log, HasSubstr("peer=ipv4:127.0.0.1:"));
  EXPECT_THAT(log, HasSubstr("principal=viewer-user "
                             "method=/vantage.v1.JobService/DeleteJob "
                             "outcome=PERMISSION_DENIED"));
  EXPECT_THAT(log, HasSubstr("outcome=UNAUTHENTICATED"));
  // Reads are not audited.
  EXPECT_THAT(log, Not(HasSubstr("method=/vantage.v1.ServerService/"
                                 "GetServerInfo outcome=OK")));
}

TEST_F(SecurityTest, TokensFileChangesAreReadWithoutRestart) {
  const std::string file = dir_.File("tokens");
  WriteFile(file, ReadFile(M().tokens_file));
  daemon_ = std::make_unique<Daemon>(
      dir_.File("data"), std::vector<std::string>{"--tokens-file", file});
  ASSERT_TRUE(daemon_->Start()) << daemon_->Log();
  v1::ServerInfo info;
  ASSERT_TRUE(Client(As("admin")).ServerInfo(&info).ok());
  // Rotate: the admin line replaced by a new secret.
  const std::string fresh = "rotated-admin-secret-0123456";
  ASSERT_EQ(Sh("printf '%s' '" + fresh + "' | " + VANTAGED_PATH +
               " hash-token --secret-stdin admin-user admin > " + file +
               ".new && mv " + file + ".new " + file),
            0);
  bool rotated = false;
  for (int i = 0; i < 100 && !rotated; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    rotated =
        Client(TokenChannel(daemon_->address(), fresh)).ServerInfo(&info).ok();
  }
  EXPECT_TRUE(rotated);
  EXPECT_EQ(Client(As("admin")).ServerInfo(&info).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  // A generated secret: the line on stdout, the token on stderr only.
  ASSERT_EQ(Sh(std::string(VANTAGED_PATH) + " hash-token bob viewer >> " +
               file + " 2>" + dir_.File("bob.err")),
            0);
  const std::string err = ReadFile(dir_.File("bob.err"));
  const std::string bob = err.substr(err.rfind(' ') + 1, 46);
  ASSERT_EQ(bob.substr(0, 3), "vt_") << err;
  EXPECT_THAT(ReadFile(file), Not(HasSubstr(bob)));
  bool added = false;
  for (int i = 0; i < 100 && !added; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    added = !Refused(CallAny(TokenChannel(daemon_->address(), bob),
                             "/vantage.v1.JobService/ListJobs"));
  }
  EXPECT_TRUE(added);
}

std::string SignJwt(const std::string& key, jwt_alg_t alg,
                    const std::map<std::string, std::string>& str,
                    const std::map<std::string, int64_t>& num) {
  jwt_t* jwt = nullptr;
  jwt_new(&jwt);
  for (const auto& [k, v] : str) jwt_add_grant(jwt, k.c_str(), v.c_str());
  for (const auto& [k, v] : num) jwt_add_grant_int(jwt, k.c_str(), v);
  jwt_set_alg(jwt, alg, reinterpret_cast<const unsigned char*>(key.data()),
              static_cast<int>(key.size()));
  char* s = jwt_encode_str(jwt);
  std::string out = s != nullptr ? s : "";
  free(s);
  jwt_free(jwt);
  return out;
}

TEST_F(SecurityTest, JwtsAreCheckedAndBadOnesRefused) {
  StartDaemon({"--workers", "0", "--jwt-issuer", "https://idp.test",
               "--jwt-key", M().jwt_public, "--jwt-audience", "vantage"});
  const std::map<std::string, std::string> good = {{"iss", "https://idp.test"},
                                                   {"aud", "vantage"},
                                                   {"sub", "dave"},
                                                   {"role", "admin"}};
  const auto call = [&](const std::string& token) {
    v1::ServerInfo info;
    return Client(TokenChannel(daemon_->address(), token)).ServerInfo(&info);
  };
  EXPECT_TRUE(call(SignJwt(M().jwt_private, JWT_ALG_ES256, good,
                           {{"exp", Now() + 300}}))
                  .ok());
  auto viewer = good;
  viewer["role"] = "viewer";
  EXPECT_EQ(call(SignJwt(M().jwt_private, JWT_ALG_ES256, viewer,
                         {{"exp", Now() + 300}}))
                .error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  auto wrong_iss = good;
  wrong_iss["iss"] = "https://evil.test";
  struct Bad {
    const char* what;
    std::string token;
  } bad[] = {
      {"expired",
       SignJwt(M().jwt_private, JWT_ALG_ES256, good, {{"exp", Now() - 600}})},
      {"wrong issuer", SignJwt(M().jwt_private, JWT_ALG_ES256, wrong_iss,
                               {{"exp", Now() + 300}})},
      {"bad signature", SignJwt(M().jwt_other_private, JWT_ALG_ES256, good,
                                {{"exp", Now() + 300}})},
      {"algorithm", SignJwt(ReadFile(M().jwt_public), JWT_ALG_HS256, good,
                            {{"exp", Now() + 300}})},
      {"malformed", SignJwt("", JWT_ALG_NONE, good, {{"exp", Now() + 300}})},
  };
  for (const auto& b : bad) {
    ASSERT_FALSE(b.token.empty()) << b.what;
    const auto st = call(b.token);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAUTHENTICATED) << b.what;
    EXPECT_THAT(st.error_message(), HasSubstr("JWT refused")) << b.what;
  }
  // alg:none really is "none" in the header.
  const std::string none = bad[4].token;
  EXPECT_EQ(none.back(), '.');
}

TEST_F(SecurityTest, QuotasRefuseWithTheLimitItsValueAndCurrentUse) {
  StartDaemon({"--workers", "0", "--quota-uploads", "1", "--quota-stored-mb",
               "1", "--quota-queued-jobs", "2", "--quota-watch-streams", "1"});
  Client op(As("operator"));
  Client op2(As("operator2"));
  int64_t stored_before = 0;  // bytes of operator's scenes before `big`
  // Concurrent uploads: one open upload (metadata sent) blocks the next.
  // The held upload's metadata and the next small upload race to the
  // server: if the small one registers first, the held one is the upload
  // refused and the small one is stored (and counted below). So each round
  // opens a fresh held upload and tries one small upload; a round ends when
  // the small upload is the one refused.
  {
    grpc::Status st;
    bool refused = false;
    for (int round = 0; round < 200 && !refused; ++round) {
      grpc::ClientContext ctx;
      v1::Scene out;
      auto w = op.scenes().UploadScene(&ctx, &out);
      v1::UploadSceneRequest md;
      md.mutable_metadata()->set_kind(v1::SCENE_KIND_WAYPOINTS);
      md.mutable_metadata()->set_crs("EPSG:28992");
      md.mutable_metadata()->set_name("held");
      ASSERT_TRUE(w->Write(md));
      std::this_thread::sleep_for(std::chrono::milliseconds(20 + 10 * round));
      const std::string small = RandomWaypointsCsv(5, 2);
      Upload(op, small, &st);
      if (st.ok()) {
        stored_before += static_cast<int64_t>(small.size());
      } else {
        refused = true;
        ASSERT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
            << st.error_message();
        EXPECT_THAT(st.error_message(),
                    HasSubstr("operator-user has 1 uploads in progress; the "
                              "per-principal limit --quota-uploads is 1"));
        EXPECT_EQ(DetailsOf(st).reason, "QUOTA_UPLOADS");
        // Another principal is not held back.
        grpc::Status st2;
        Upload(op2, RandomWaypointsCsv(5, 3), &st2);
        EXPECT_TRUE(st2.ok()) << st2.error_message();
      }
      ctx.TryCancel();
      w->Finish();
    }
    ASSERT_TRUE(refused) << "no upload was refused while another was open";
  }
  // Bytes stored: 1 MiB each; ~0.6 MiB fits once.
  grpc::Status st;
  const std::string big = RandomWaypointsCsv(22000, 4);
  ASSERT_GT(big.size(), 600'000u);
  ASSERT_LT(big.size(), 1'000'000u);
  std::string scene;
  for (int i = 0; i < 50; ++i) {  // the held upload's slot frees soon
    scene = Upload(op, big, &st);
    if (st.error_code() != grpc::StatusCode::RESOURCE_EXHAUSTED ||
        DetailsOf(st).reason != "QUOTA_UPLOADS")
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(st.ok()) << st.error_message();
  Upload(op, big, &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  // What it stores now (the first scene) and what this upload had sent.
  EXPECT_THAT(st.error_message(),
              HasSubstr("operator-user stores " +
                        std::to_string(stored_before +
                                       static_cast<int64_t>(big.size())) +
                        " bytes of scenes and this upload "));
  EXPECT_THAT(st.error_message(),
              HasSubstr("the per-principal limit --quota-stored-mb is 1 MiB"));
  EXPECT_EQ(DetailsOf(st).reason, "QUOTA_STORED_BYTES");
  Upload(op2, big, &st);
  EXPECT_TRUE(st.ok()) << "operator2 has its own budget: "
                       << st.error_message();
  // Queued jobs (no workers: they stay QUEUED).
  EXPECT_FALSE(op.SubmitRoute(scene, v1::RouteParams()).empty());
  const std::string job = op.SubmitRoute(scene, v1::RouteParams());
  EXPECT_FALSE(job.empty());
  v1::SubmitJobRequest req;
  req.set_type(v1::JOB_TYPE_ROUTE);
  req.add_scene_ids(scene);
  req.mutable_route();
  v1::SubmitJobResponse resp;
  st = op.Submit(req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(st.error_message(),
              HasSubstr("operator-user has 2 queued jobs; the per-principal "
                        "limit --quota-queued-jobs is 2"));
  EXPECT_TRUE(op2.Submit(req, &resp).ok());
  // The job records its submitter.
  v1::Job got;
  ASSERT_TRUE(op.GetJob(job, &got).ok());
  EXPECT_EQ(got.labels().at("vantage.principal"), "operator-user");
  // WatchJob streams.
  grpc::ClientContext first_ctx;
  v1::WatchJobRequest wreq;
  wreq.set_job_id(job);
  auto first = op.jobs().WatchJob(&first_ctx, wreq);
  v1::JobEvent e;
  ASSERT_TRUE(first->Read(&e));
  grpc::ClientContext second_ctx;
  auto second = op.jobs().WatchJob(&second_ctx, wreq);
  EXPECT_FALSE(second->Read(&e));
  st = second->Finish();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(st.error_message(),
              HasSubstr("operator-user has 1 open WatchJob streams; the "
                        "per-principal limit --quota-watch-streams is 1"));
  grpc::ClientContext other_ctx;
  auto other = op2.jobs().WatchJob(&other_ctx, wreq);
  EXPECT_TRUE(other->Read(&e));
  other_ctx.TryCancel();
  other->Finish();
  first_ctx.TryCancel();
  first->Finish();
}

TEST_F(SecurityTest, CliWithTlsCaAndTokenEndToEnd) {
  StartDaemon({"--workers", "0", "--tls-cert", M().server_cert, "--tls-key",
               M().server_key},
              Tls());
  const std::string ca = " --timeout 10 --tls --ca " + M().dir->File("ca.pem");
  const std::string server = daemon_->address();
  CliRun r =
      Cli(server, ca + " --token " + M().secret["admin"] + " server info");
  EXPECT_EQ(r.code, 0) << r.all();
  EXPECT_THAT(r.out, HasSubstr("vantage.v1"));
  // The token from a file and from VANTAGE_TOKEN.
  WriteFile(dir_.File("tok"), M().secret["operator"] + "\n");
  const std::string csv = dir_.File("w.csv");
  WriteFile(csv, RandomWaypointsCsv(5, 9));
  r = Cli(server, ca + " --token-file " + dir_.File("tok") +
                      " scene upload --kind waypoints --crs EPSG:28992 " + csv);
  EXPECT_EQ(r.code, 0) << r.all();
  r = Cli(server, ca + " --token-file " + dir_.File("tok") + " server info");
  EXPECT_EQ(r.code, 1) << r.all();
  EXPECT_THAT(r.err, HasSubstr("PERMISSION_DENIED"));
  r = Cli(server, ca + " scene list");
  EXPECT_EQ(r.code, 1) << r.all();
  EXPECT_THAT(r.err, HasSubstr("UNAUTHENTICATED"));
  r = Cli(server + " VANTAGE_TOKEN=" + M().secret["viewer"],
          ca + " scene list");
  EXPECT_EQ(r.code, 0) << r.all();
  // Plaintext to the TLS port: unavailable (exit 3).
  r = Cli(server,
          " --timeout 5 --token " + M().secret["admin"] + " server info");
  EXPECT_EQ(r.code, 3) << r.all();
  // mTLS flags read their files.
  r = Cli(server, ca + " --cert /nonexistent --key /nonexistent server info");
  EXPECT_EQ(r.code, 1);
  EXPECT_THAT(r.err, HasSubstr("cannot read"));
}

// Runs vantaged with `args` until it exits or 5 s pass; exit code (-1:
// still running, then killed) and its output.
std::pair<int, std::string> RunVantaged(const std::string& dir,
                                        const std::string& args) {
  const std::string log = dir + "/run.log";
  const std::string cmd = "timeout -s KILL 5 " + std::string(VANTAGED_PATH) +
                          " --data-dir " + dir + "/d " + args + " >" + log +
                          " 2>&1";
  const int st = std::system(cmd.c_str());
  const int code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return {code == 137 ? -1 : code, ReadFile(log)};
}

TEST_F(SecurityTest, NonLoopbackPlaintextOrNoAuthIsRefusedWithoutInsecure) {
  auto [code, out] = RunVantaged(dir_.path(), "--listen 0.0.0.0:0");
  EXPECT_EQ(code, 1) << out;
  EXPECT_THAT(out, HasSubstr("refusing to serve plaintext on 0.0.0.0:0"));
  std::tie(code, out) = RunVantaged(
      dir_.path(), "--listen 0.0.0.0:0 --tls-cert " + M().server_cert +
                       " --tls-key " + M().server_key);
  EXPECT_EQ(code, 1) << out;
  EXPECT_THAT(out, HasSubstr("without authentication"));
  std::tie(code, out) = RunVantaged(
      dir_.path(), "--listen [::]:0 --tokens-file " + M().tokens_file);
  EXPECT_EQ(code, 1) << out;
  EXPECT_THAT(out, HasSubstr("refusing to serve plaintext"));
  // --insecure: it starts (and is killed by timeout).
  std::tie(code, out) =
      RunVantaged(dir_.path(), "--listen 0.0.0.0:0 --insecure");
  EXPECT_EQ(code, -1) << out;
  EXPECT_THAT(out, HasSubstr("listening on port"));
  // TLS and tokens: starts without --insecure.
  std::tie(code, out) = RunVantaged(
      dir_.path(), "--listen 0.0.0.0:0 --tls-cert " + M().server_cert +
                       " --tls-key " + M().server_key + " --tokens-file " +
                       M().tokens_file);
  EXPECT_EQ(code, -1) << out;
  EXPECT_THAT(out, HasSubstr("TLS, bearer tokens required"));
  // Half a TLS configuration is an error.
  std::tie(code, out) =
      RunVantaged(dir_.path(), "--tls-cert " + M().server_cert);
  EXPECT_EQ(code, 1) << out;
  EXPECT_THAT(out,
              HasSubstr("--tls-cert and --tls-key must be given together"));
}

TEST_F(SecurityTest, HostileAuthorizationHeadersAreRefusedAndTheServerLives) {
  StartDaemon({"--workers", "0"});
  v1::ServerInfo info;
  std::mt19937 rng(5);
  // gRPC clients refuse to send a header value with bytes outside
  // 0x20-0x7e (and the server's HTTP/2 layer refuses them too), so the
  // "binary" garbage that can reach the server is every printable byte.
  std::string garbage(600, ' ');
  for (auto& c : garbage) c = static_cast<char>(0x20 + rng() % 95);
  std::string printable_garbage(600, ' ');
  for (auto& c : printable_garbage) c = static_cast<char>(0x21 + rng() % 94);
  const std::string huge(64 * 1024, 'A');
  const std::string ten_k(10'000, 'b');
  for (const std::string& value :
       {"Bearer " + huge, "Bearer " + ten_k, "Bearer " + std::string(7000, 'c'),
        "Bearer " + garbage, "Bearer " + printable_garbage, garbage,
        std::string("Bearer"), std::string("Bearer  "),
        "Bearer " + M().secret["admin"] + " " + M().secret["admin"]}) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::seconds(5));
    ctx.AddMetadata("authorization", value);
    const auto st =
        v1::ServerService::NewStub(daemon_->Channel())
            ->GetServerInfo(&ctx, v1::GetServerInfoRequest(), &info);
    EXPECT_FALSE(st.ok()) << value.substr(0, 20);
    // A connection the server closed for an oversized header is reopened
    // after gRPC's reconnect backoff: healthy again within a few seconds.
    bool healthy = false;
    for (int i = 0; i < 50 && !healthy; ++i) {
      healthy = daemon_->Healthy();
      if (!healthy) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    EXPECT_TRUE(healthy) << value.substr(0, 20);
  }
  // Two authorization headers, one of them good: refused.
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer " + M().secret["admin"]);
  ctx.AddMetadata("authorization", "Bearer " + M().secret["viewer"]);
  const auto two = v1::ServerService::NewStub(daemon_->Channel())
                       ->GetServerInfo(&ctx, v1::GetServerInfoRequest(), &info);
  EXPECT_EQ(two.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(Client(As("admin")).ServerInfo(&info).ok());
  EXPECT_THAT(daemon_->Log(), Not(HasSubstr(ten_k.substr(0, 100))));
}

}  // namespace
}  // namespace vantage::testing
