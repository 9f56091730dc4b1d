// Unit tests of server/auth: the role table against the service
// descriptors, the tokens file parser (malformed input included), secret
// matching, the JWT verifier's refusals and the loopback rule.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <jwt.h>
#include <openssl/ec.h>
#include <openssl/evp.h>
#include <openssl/pem.h>

#include <chrono>
#include <memory>
#include <random>
#include <set>
#include <string>

#include "core/common/strings.h"
#include "server/auth/authenticator.h"
#include "server/auth/call_peer.h"
#include "server/auth/jwt_verifier.h"
#include "server/auth/roles.h"
#include "server/auth/static_tokens.h"
#include "server/server.h"
#include "tests/support/api_methods.h"
#include "vantage/v1/job.grpc.pb.h"
#include "vantage/v1/mission.grpc.pb.h"
#include "vantage/v1/scene.grpc.pb.h"
#include "vantage/v1/server.grpc.pb.h"

namespace vantage::server::auth {
namespace {

using ::testing::HasSubstr;

// What issue 10 asks of each role, written out independently of roles.cc:
// viewer reads, operator also submits, cancels and uploads, admin also
// deletes and reads server info.
Role ExpectedRole(const std::string& method) {
  static const std::set<std::string> kOperator = {
      "/vantage.v1.SceneService/UploadScene",
      "/vantage.v1.JobService/SubmitJob", "/vantage.v1.JobService/CancelJob"};
  static const std::set<std::string> kAdmin = {
      "/vantage.v1.SceneService/DeleteScene",
      "/vantage.v1.JobService/DeleteJob",
      "/vantage.v1.ServerService/GetServerInfo"};
  if (kOperator.count(method)) return Role::kOperator;
  if (kAdmin.count(method)) return Role::kAdmin;
  return Role::kViewer;
}

TEST(RoleTableTest, EveryMethodOfEveryServiceHasTheRoleTheIssueAsks) {
  const auto methods = vantage::testing::ApiMethods();
  ASSERT_GE(methods.size(), 15u);
  for (const std::string& m : methods) {
    const auto rule = FindMethodRule(m);
    ASSERT_TRUE(rule.has_value()) << m << " is missing from the role table";
    EXPECT_EQ(rule->required, ExpectedRole(m)) << m;
    // Everything an operator or admin needs changes state, except server
    // info (a read that is admin-only).
    EXPECT_EQ(rule->mutating,
              rule->required != Role::kViewer &&
                  m != "/vantage.v1.ServerService/GetServerInfo")
        << m;
  }
  // And nothing in the table that the API does not have.
  EXPECT_EQ(MethodRules().size(), methods.size());
}

TEST(RoleTableTest, UnknownMethodsAreNotInTheTable) {
  EXPECT_FALSE(FindMethodRule("/vantage.v1.JobService/Nope"));
  EXPECT_FALSE(FindMethodRule(""));
  EXPECT_FALSE(FindMethodRule("/grpc.health.v1.Health/Check"));
  EXPECT_TRUE(IsHealthMethod("/grpc.health.v1.Health/Watch"));
  EXPECT_TRUE(IsReflectionMethod(
      "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo"));
  EXPECT_FALSE(IsHealthMethod("/vantage.v1.JobService/GetJob"));
}

TEST(RoleTest, ParseAndOrder) {
  EXPECT_EQ(*ParseRole("viewer"), Role::kViewer);
  EXPECT_EQ(*ParseRole("operator"), Role::kOperator);
  EXPECT_EQ(*ParseRole("admin"), Role::kAdmin);
  EXPECT_FALSE(ParseRole("Admin").ok());
  EXPECT_FALSE(ParseRole("").ok());
  EXPECT_FALSE(ParseRole("none").ok());
  EXPECT_LT(Role::kViewer, Role::kOperator);
  EXPECT_LT(Role::kOperator, Role::kAdmin);
  EXPECT_EQ(RoleName(Role::kOperator), "operator");
}

// --- static tokens ---

TEST(StaticTokensTest, LineRoundTripsAndMatchesOnlyItsSecret) {
  const std::string secret = NewSecret();
  EXPECT_EQ(secret.size(), 3u + 43u);
  EXPECT_NE(secret, NewSecret());
  auto line = TokenFileLine("alice", Role::kOperator, secret);
  ASSERT_TRUE(line.ok()) << line.status();
  EXPECT_EQ(line->find(secret), std::string::npos) << "secret in the clear";
  auto line2 = TokenFileLine("bob", Role::kViewer, "bob-secret-0123456789");
  ASSERT_TRUE(line2.ok());
  auto tokens = ParseTokenFile("# comment\n\n" + *line + "\n" + *line2 + "\n");
  ASSERT_TRUE(tokens.ok()) << tokens.status();
  ASSERT_EQ(tokens->size(), 2u);
  const StaticToken* t = MatchSecret(*tokens, secret);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->principal, "alice");
  EXPECT_EQ(t->role, Role::kOperator);
  EXPECT_EQ(MatchSecret(*tokens, "bob-secret-0123456789")->principal, "bob");
  EXPECT_EQ(MatchSecret(*tokens, secret + "x"), nullptr);
  EXPECT_EQ(MatchSecret(*tokens, secret.substr(0, secret.size() - 1)), nullptr);
  EXPECT_EQ(MatchSecret(*tokens, ""), nullptr);
  // The same secret under another salt hashes differently.
  auto again = TokenFileLine("alice", Role::kOperator, secret);
  EXPECT_NE(*again, *line);
}

TEST(StaticTokensTest, RefusesBadLinesWithTheLineNumber) {
  const std::string good =
      *TokenFileLine("alice", Role::kAdmin, "0123456789abcdef0123");
  const std::string hash = good.substr(good.rfind(' ') + 1);
  struct Case {
    std::string text;
    std::string want;
  } cases[] = {
      {"alice admin", "3 fields"},
      {"alice admin " + hash + " extra", "3 fields"},
      {"al ice admin " + hash, "3 fields"},
      {"alice root " + hash, "unknown role"},
      {"al/ce admin " + hash, "principal"},
      {std::string(65, 'a') + " admin " + hash, "principal"},
      {"alice admin md5:" + hash.substr(7), "sha256:"},
      {"alice admin sha256:zz", "32 hex salt"},
      {"alice admin " + hash.substr(0, hash.size() - 1),
       "64 hex"},  // truncated
      {"alice admin " + hash + "00", "64 hex"},
      {"alice admin " + hash.substr(0, 20) + "g" + hash.substr(21), "hex"},
      {good + "\n" + good, "appears twice"},
  };
  for (const auto& c : cases) {
    auto r = ParseTokenFile("# head\n" + c.text + "\n");
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_THAT(std::string(r.status().message()), HasSubstr(c.want)) << c.text;
    EXPECT_THAT(std::string(r.status().message()),
                HasSubstr(c.want == "appears twice" ? "line 3" : "line 2"));
    EXPECT_EQ(std::string(r.status().message()).find(hash.substr(7, 32)),
              std::string::npos)
        << "error echoes the hash";
  }
  EXPECT_TRUE(ParseTokenFile("").ok());
  EXPECT_TRUE(ParseTokenFile(good + "\r\n").ok());
  EXPECT_TRUE(ParseTokenFile(good).ok());  // no final newline
}

TEST(StaticTokensTest, BitFlipsAndGarbageNeverCrashOrMatchWrongly) {
  const std::string secret = "a-long-enough-secret-1234";
  const std::string good = *TokenFileLine("alice", Role::kViewer, secret);
  std::mt19937 rng(7);
  for (int i = 0; i < 2000; ++i) {
    std::string t = good;
    const size_t at = rng() % t.size();
    t[at] = static_cast<char>(t[at] ^ (1 << (rng() % 8)));
    auto r = ParseTokenFile(t);
    if (r.ok() && !r->empty()) {
      // A flip that still parses changed the principal, role, salt or
      // hash: the secret matches only if it left the hash and salt alone
      // (hex digits may change case).
      const StaticToken* m = MatchSecret(*r, secret);
      if (m != nullptr) {
        EXPECT_EQ(ToLower(t.substr(t.find("sha256:"))),
                  good.substr(good.find("sha256:")));
      }
    }
  }
  std::string garbage(1 << 20, '\0');
  for (auto& c : garbage) c = static_cast<char>(rng());
  EXPECT_FALSE(ParseTokenFile(garbage).ok());
  // A huge single field.
  EXPECT_FALSE(ParseTokenFile(std::string(1 << 20, 'a')).ok());
}

TEST(StaticTokensTest, TokenFileLineRefusesBadInput) {
  EXPECT_FALSE(TokenFileLine("", Role::kAdmin, "0123456789abcdef").ok());
  EXPECT_FALSE(TokenFileLine("a b", Role::kAdmin, "0123456789abcdef").ok());
  EXPECT_FALSE(TokenFileLine("alice", Role::kNone, "0123456789abcdef").ok());
  EXPECT_FALSE(TokenFileLine("alice", Role::kAdmin, "short").ok());
}

// --- JWT ---

struct KeyPair {
  std::string private_pem;
  std::string public_pem;
};

KeyPair NewEcKey() {
  EVP_PKEY* pkey = EVP_EC_gen("P-256");
  KeyPair out;
  BIO* b = BIO_new(BIO_s_mem());
  PEM_write_bio_PrivateKey(b, pkey, nullptr, nullptr, 0, nullptr, nullptr);
  char* data = nullptr;
  long n = BIO_get_mem_data(b, &data);
  out.private_pem.assign(data, static_cast<size_t>(n));
  BIO_free(b);
  b = BIO_new(BIO_s_mem());
  PEM_write_bio_PUBKEY(b, pkey);
  n = BIO_get_mem_data(b, &data);
  out.public_pem.assign(data, static_cast<size_t>(n));
  BIO_free(b);
  EVP_PKEY_free(pkey);
  return out;
}

int64_t Now() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

struct Claims {
  std::string iss = "https://idp.test";
  std::string aud = "vantage";
  std::string sub = "carol";
  std::string role = "operator";
  int64_t exp = Now() + 600;
  int64_t nbf = 0;
  std::string roles_json;  // e.g. ["viewer","admin"]: replaces role
};

std::string Sign(jwt_alg_t alg, const std::string& key, const Claims& c) {
  jwt_t* jwt = nullptr;
  jwt_new(&jwt);
  if (!c.iss.empty()) jwt_add_grant(jwt, "iss", c.iss.c_str());
  if (!c.aud.empty()) jwt_add_grant(jwt, "aud", c.aud.c_str());
  if (!c.sub.empty()) jwt_add_grant(jwt, "sub", c.sub.c_str());
  if (!c.roles_json.empty()) {
    jwt_add_grants_json(jwt, ("{\"roles\":" + c.roles_json + "}").c_str());
  } else if (!c.role.empty()) {
    jwt_add_grant(jwt, "role", c.role.c_str());
  }
  if (c.exp != 0) jwt_add_grant_int(jwt, "exp", c.exp);
  if (c.nbf != 0) jwt_add_grant_int(jwt, "nbf", c.nbf);
  jwt_set_alg(jwt, alg, reinterpret_cast<const unsigned char*>(key.data()),
              static_cast<int>(key.size()));
  char* s = jwt_encode_str(jwt);
  std::string out = s != nullptr ? s : "";
  free(s);
  jwt_free(jwt);
  return out;
}

std::string B64Url(const std::string& in) {
  std::string b64(4 * ((in.size() + 2) / 3) + 1, '\0');
  const int n =
      EVP_EncodeBlock(reinterpret_cast<unsigned char*>(b64.data()),
                      reinterpret_cast<const unsigned char*>(in.data()),
                      static_cast<int>(in.size()));
  b64.resize(static_cast<size_t>(n));
  while (!b64.empty() && b64.back() == '=') b64.pop_back();
  for (auto& ch : b64) {
    if (ch == '+') ch = '-';
    if (ch == '/') ch = '_';
  }
  return b64;
}

class JwtTest : public ::testing::Test {
 protected:
  void SetUp() override {
    key_ = NewEcKey();
    JwtOptions o;
    o.issuer = "https://idp.test";
    o.audience = "vantage";
    o.key = key_.public_pem;
    auto v = JwtVerifier::Create(o);
    ASSERT_TRUE(v.ok()) << v.status();
    verifier_ = std::make_unique<JwtVerifier>(std::move(*v));
  }
  absl::Status Check(const std::string& token) {
    return verifier_->Verify(token, Now()).status();
  }
  KeyPair key_;
  std::unique_ptr<JwtVerifier> verifier_;
};

TEST_F(JwtTest, AcceptsAValidEs256TokenWithItsRole) {
  EXPECT_EQ(verifier_->algorithm(), "ES256");
  auto id = verifier_->Verify(Sign(JWT_ALG_ES256, key_.private_pem, {}), Now());
  ASSERT_TRUE(id.ok()) << id.status();
  EXPECT_EQ(id->subject, "carol");
  EXPECT_EQ(id->role, Role::kOperator);
  Claims c;
  c.roles_json = R"(["viewer","admin","bogus"])";
  id = verifier_->Verify(Sign(JWT_ALG_ES256, key_.private_pem, c), Now());
  ASSERT_TRUE(id.ok()) << id.status();
  EXPECT_EQ(id->role, Role::kAdmin);  // the highest one listed
}

TEST_F(JwtTest, RefusesExpiredNotYetValidWrongIssuerAudienceSubjectRole) {
  const auto refused = [&](Claims c, const char* why) {
    const absl::Status s = Check(Sign(JWT_ALG_ES256, key_.private_pem, c));
    EXPECT_TRUE(absl::IsUnauthenticated(s)) << why << ": " << s;
    EXPECT_THAT(std::string(s.message()), HasSubstr(why));
  };
  Claims c;
  c.exp = Now() - 120;  // beyond the 30 s leeway
  refused(c, "expired");
  c = {};
  c.exp = 0;
  refused(c, "no exp");
  c = {};
  c.nbf = Now() + 120;
  refused(c, "not valid yet");
  c = {};
  c.iss = "https://evil.test";
  refused(c, "wrong issuer");
  c = {};
  c.aud = "someone-else";
  refused(c, "wrong audience");
  c = {};
  c.sub = "";
  refused(c, "no subject");
  c = {};
  c.role = "root";
  refused(c, "no known role");
  // Within the leeway: accepted.
  c = {};
  c.exp = Now() - 5;
  EXPECT_TRUE(Check(Sign(JWT_ALG_ES256, key_.private_pem, c)).ok());
}

TEST_F(JwtTest, RefusesWrongSignatureAlgNoneAndKeyConfusion) {
  // Signed by another key.
  EXPECT_TRUE(absl::IsUnauthenticated(
      Check(Sign(JWT_ALG_ES256, NewEcKey().private_pem, {}))));
  // alg: none, no signature.
  const std::string claims =
      R"({"iss":"https://idp.test","aud":"vantage","sub":"mallory","role":"admin","exp":)" +
      std::to_string(Now() + 600) + "}";
  const std::string none =
      B64Url(R"({"alg":"none","typ":"JWT"})") + "." + B64Url(claims) + ".";
  EXPECT_TRUE(absl::IsUnauthenticated(Check(none)));
  EXPECT_TRUE(absl::IsUnauthenticated(
      Check(none + B64Url("x"))));  // none with a bogus signature
  // HS256 "signed" with the public key's text as the HMAC secret.
  const std::string confused = Sign(JWT_ALG_HS256, key_.public_pem, {});
  ASSERT_FALSE(confused.empty());
  const absl::Status s = Check(confused);
  EXPECT_TRUE(absl::IsUnauthenticated(s)) << s;
  // A good token with its payload altered (bit flip in the claims).
  std::string t = Sign(JWT_ALG_ES256, key_.private_pem, {});
  const size_t dot = t.find('.');
  t[dot + 5] = t[dot + 5] == 'A' ? 'B' : 'A';
  EXPECT_TRUE(absl::IsUnauthenticated(Check(t)));
}

TEST_F(JwtTest, MalformedTokensAreRefused) {
  const std::string good = Sign(JWT_ALG_ES256, key_.private_pem, {});
  for (const std::string& t :
       {std::string(""), std::string("a.b.c"), std::string(".."),
        good.substr(0, good.size() / 2), good + "x",
        std::string(9000, 'a') + ".b.c", std::string("\xff\xfe.\x00.x", 7)}) {
    EXPECT_TRUE(absl::IsUnauthenticated(Check(t))) << t.substr(0, 40);
  }
  std::mt19937 rng(3);
  for (int i = 0; i < 500; ++i) {
    std::string t = good;
    const size_t at = rng() % t.size();
    // The last character of a base64url segment may carry unused bits: a
    // flip there can decode to the same bytes.
    if (at + 1 == t.size() || t[at + 1] == '.') continue;
    t[at] = static_cast<char>(t[at] ^ (1 << (rng() % 8)));
    EXPECT_FALSE(Check(t).ok()) << "flip at " << at;
  }
}

TEST(JwtCreateTest, Hs256NeedsALongSecretAndKeysMustBePublic) {
  JwtOptions o;
  o.issuer = "i";
  o.key = "short";
  EXPECT_FALSE(JwtVerifier::Create(o).ok());
  o.key = std::string(32, 's');
  auto v = JwtVerifier::Create(o);
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(v->algorithm(), "HS256");
  Claims c;
  c.iss = "i";
  c.aud = "";
  EXPECT_TRUE(v->Verify(Sign(JWT_ALG_HS256, o.key, c), Now()).ok());
  EXPECT_FALSE(
      v->Verify(Sign(JWT_ALG_HS256, std::string(32, 't'), c), Now()).ok());
  o.key = NewEcKey().private_pem;
  EXPECT_FALSE(JwtVerifier::Create(o).ok());
  o.key = "-----BEGIN PUBLIC KEY-----\nAAAA\n-----END PUBLIC KEY-----\n";
  EXPECT_FALSE(JwtVerifier::Create(o).ok());
  o.key = std::string(32, 's');
  o.issuer = "";
  EXPECT_FALSE(JwtVerifier::Create(o).ok());
}

// --- the authenticator ---

TEST(AuthenticatorTest, OffMeansAnonymousAdmin) {
  auto a = Authenticator::Create({});
  ASSERT_TRUE(a.ok());
  EXPECT_FALSE((*a)->enabled());
  auto id = (*a)->Authenticate("", "", Now());
  ASSERT_TRUE(id.ok());
  EXPECT_EQ(id->principal, "anonymous");
  EXPECT_EQ(id->role, Role::kAdmin);
}

TEST(AuthenticatorTest, BearerParsingAndCertificates) {
  const std::string path =
      ::testing::TempDir() + "/auth_test_tokens_" + std::to_string(::getpid());
  const std::string secret = "operator-secret-0123456789";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs((*TokenFileLine("ops", Role::kOperator, secret) + "\n").c_str(),
               f);
    std::fclose(f);
  }
  AuthOptions o;
  o.tokens_file = path;
  o.client_cert_role = Role::kViewer;
  auto a = Authenticator::Create(o);
  ASSERT_TRUE(a.ok()) << a.status();
  auto& auth = **a;
  EXPECT_TRUE(auth.enabled());
  EXPECT_EQ(auth.Authenticate("Bearer " + secret, "", Now())->principal, "ops");
  EXPECT_EQ(auth.Authenticate("bearer " + secret, "", Now())->role,
            Role::kOperator);
  for (const std::string& bad :
       {std::string("Bearer wrong-secret-000000000"), "Basic " + secret, secret,
        std::string("Bearer "), std::string("Bearer a b"),
        "Bearer " + secret + "\x01", "Bearer " + std::string(9000, 'a')}) {
    EXPECT_TRUE(
        absl::IsUnauthenticated(auth.Authenticate(bad, "", Now()).status()))
        << bad.substr(0, 30);
  }
  EXPECT_TRUE(
      absl::IsUnauthenticated(auth.Authenticate("", "", Now()).status()));
  auto cert = auth.Authenticate("", "robot-1", Now());
  ASSERT_TRUE(cert.ok());
  EXPECT_EQ(cert->principal, "cn:robot-1");
  EXPECT_EQ(cert->role, Role::kViewer);
  // A token wins over the certificate.
  EXPECT_EQ(auth.Authenticate("Bearer " + secret, "robot-1", Now())->principal,
            "ops");
  // Rotation: a new file replaces the tokens (mtime/size change).
  const std::string secret2 = "rotated-secret-0123456789";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(
        (*TokenFileLine("ops2", Role::kAdmin, secret2) + "\n# x\n").c_str(), f);
    std::fclose(f);
  }
  EXPECT_TRUE(auth.ReloadIfChanged().ok());
  EXPECT_FALSE(auth.Authenticate("Bearer " + secret, "", Now()).ok());
  EXPECT_EQ(auth.Authenticate("Bearer " + secret2, "", Now())->principal,
            "ops2");
  // A broken file keeps the tokens read before.
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("broken line\n", f);
    std::fclose(f);
  }
  EXPECT_FALSE(auth.ReloadIfChanged().ok());
  EXPECT_TRUE(auth.Authenticate("Bearer " + secret2, "", Now()).ok());
  std::remove(path.c_str());
}

TEST(AuthenticatorTest, MissingOrBadTokensFileRefusesToStart) {
  AuthOptions o;
  o.tokens_file = "/nonexistent/tokens";
  EXPECT_FALSE(Authenticator::Create(o).ok());
}

// --- what the HTTP gateway vouches for (call_peer.h) ---

TEST(CallPeerTest, GatewayValuesNeedTheProcessSecret) {
  const std::string secret = GatewaySecret();
  ASSERT_EQ(secret.size(), 64u);
  EXPECT_EQ(GatewaySecret(), secret);  // one per process
  const auto ref = [](std::string_view v) {
    return grpc::string_ref(v.data(), v.size());
  };
  const std::string cn = "robot-\xc3\xa9";  // UTF-8, passed byte for byte
  ClientMetadata md = {{ref(kHttpClientCnHeader), ref(cn)},
                       {ref(kHttpPeerHeader), ref("ipv4:10.0.0.7:5")},
                       {ref(kGatewaySecretHeader), ref(secret)}};
  EXPECT_EQ(FromGateway(md, kHttpClientCnHeader), cn);
  EXPECT_EQ(FromGateway(md, kHttpPeerHeader), "ipv4:10.0.0.7:5");
  EXPECT_EQ(FromGateway(md, "x-other"), std::nullopt);
  // Anyone else's headers: a wrong, short, long or missing secret.
  std::string flipped = secret;
  flipped[17] = flipped[17] == 'a' ? 'b' : 'a';
  for (const std::string& forged : {flipped, secret.substr(0, 63), secret + "0",
                                    std::string(), std::string(64, '0')}) {
    ClientMetadata f = {{ref(kHttpClientCnHeader), ref("admin-bot")},
                        {ref(kGatewaySecretHeader), ref(forged)}};
    EXPECT_EQ(FromGateway(f, kHttpClientCnHeader), std::nullopt)
        << forged.size();
  }
  ClientMetadata none = {{ref(kHttpClientCnHeader), ref("admin-bot")}};
  EXPECT_EQ(FromGateway(none, kHttpClientCnHeader), std::nullopt);
}

// --- the loopback rule ---

TEST(LoopbackTest, OnlyLoopbackAddresses) {
  for (const char* ok :
       {"127.0.0.1:50051", "127.1.2.3:0", "localhost:50051", "[::1]:50051",
        "unix:/tmp/vantage.sock", "ipv4:127.0.0.1:1"}) {
    EXPECT_TRUE(IsLoopbackListen(ok)) << ok;
  }
  for (const char* bad :
       {"0.0.0.0:50051", "[::]:50051", "10.0.0.1:50051", "example.com:50051",
        "128.0.0.1:1", "127.0.0.1.evil.com:1", "127.0.0:1", "[::1", ":50051",
        "127.0.0.256:1", "localhost.evil:1"}) {
    EXPECT_FALSE(IsLoopbackListen(bad)) << bad;
  }
}

}  // namespace
}  // namespace vantage::server::auth
