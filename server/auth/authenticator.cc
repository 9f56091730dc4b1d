#include "server/auth/authenticator.h"

#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <fstream>
#include <sstream>

#include "core/common/strings.h"

namespace vantage::server::auth {

namespace {

// RFC 6750 section 2.1: b64token = 1*( ALPHA / DIGIT / "-" / "." / "_" /
// "~" / "+" / "/" ) *"=".
bool IsB64Token(std::string_view t) {
  if (t.empty()) return false;
  for (const char c : t) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                    (c >= '0' && c <= '9') || c == '-' || c == '.' ||
                    c == '_' || c == '~' || c == '+' || c == '/' || c == '=';
    if (!ok) return false;
  }
  return true;
}

bool LooksLikeJwt(std::string_view t) {
  size_t dots = 0;
  for (const char c : t) dots += c == '.';
  return dots == 2;
}

constexpr size_t kMaxAuthorization = 8192;

}  // namespace

absl::StatusOr<std::unique_ptr<Authenticator>> Authenticator::Create(
    AuthOptions options) {
  std::unique_ptr<Authenticator> a(new Authenticator());
  a->options_ = std::move(options);
  if (a->options_.jwt) {
    auto v = JwtVerifier::Create(*a->options_.jwt);
    if (!v.ok()) return v.status();
    a->jwt_ = std::move(*v);
  }
  if (!a->options_.tokens_file.empty()) {
    if (absl::Status s = a->LoadTokens(); !s.ok()) return s;
  }
  a->enabled_ = a->jwt_.has_value() || !a->options_.tokens_file.empty() ||
                a->options_.client_cert_role != Role::kNone;
  return a;
}

absl::Status Authenticator::LoadTokens() {
  const std::string& path = options_.tokens_file;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    return absl::NotFoundError(StrCat("cannot stat tokens file ", path));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(StrCat("cannot read tokens file ", path));
  std::stringstream ss;
  ss << in.rdbuf();
  auto parsed = ParseTokenFile(ss.str());
  if (!parsed.ok()) {
    return absl::InvalidArgumentError(
        StrCat(path, ": ", parsed.status().message()));
  }
  std::lock_guard<std::mutex> lock(mu_);
  tokens_ =
      std::make_shared<const std::vector<StaticToken>>(std::move(*parsed));
  tokens_mtime_ns_ = static_cast<int64_t>(st.st_mtim.tv_sec) * 1'000'000'000 +
                     st.st_mtim.tv_nsec;
  tokens_size_ = static_cast<int64_t>(st.st_size);
  spdlog::info("tokens file {}: {} principal(s)", path, tokens_->size());
  return absl::OkStatus();
}

absl::Status Authenticator::ReloadIfChanged() {
  if (options_.tokens_file.empty()) return absl::OkStatus();
  struct stat st {};
  if (::stat(options_.tokens_file.c_str(), &st) != 0) {
    return absl::NotFoundError(
        StrCat("tokens file ", options_.tokens_file,
               " is gone; keeping the tokens read before"));
  }
  const int64_t mtime =
      static_cast<int64_t>(st.st_mtim.tv_sec) * 1'000'000'000 +
      st.st_mtim.tv_nsec;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (mtime == tokens_mtime_ns_ &&
        static_cast<int64_t>(st.st_size) == tokens_size_) {
      return absl::OkStatus();
    }
  }
  absl::Status s = LoadTokens();
  if (!s.ok()) {
    spdlog::error("{}; keeping the tokens read before", s.message());
    // Do not retry a broken file every second: wait for the next change.
    std::lock_guard<std::mutex> lock(mu_);
    tokens_mtime_ns_ = mtime;
    tokens_size_ = static_cast<int64_t>(st.st_size);
  }
  return s;
}

absl::StatusOr<Identity> Authenticator::Authenticate(
    std::string_view authorization, std::string_view cert_cn, int64_t now_s) {
  if (!enabled_) return Identity{std::string(kAnonymous), Role::kAdmin, "none"};
  if (authorization.empty()) {
    if (!cert_cn.empty() && options_.client_cert_role != Role::kNone) {
      return Identity{StrCat("cn:", cert_cn), options_.client_cert_role,
                      "cert"};
    }
    return absl::UnauthenticatedError(
        "no credentials: send the metadata 'authorization: Bearer <token>'");
  }
  if (authorization.size() > kMaxAuthorization) {
    return absl::UnauthenticatedError("authorization header too long");
  }
  constexpr std::string_view kBearer = "bearer ";
  if (authorization.size() <= kBearer.size() ||
      ToLower(std::string(authorization.substr(0, kBearer.size()))) !=
          kBearer) {
    return absl::UnauthenticatedError("authorization must be 'Bearer <token>'");
  }
  std::string_view token = authorization.substr(kBearer.size());
  while (!token.empty() && token.front() == ' ') token.remove_prefix(1);
  if (!IsB64Token(token)) {
    return absl::UnauthenticatedError(
        "the bearer token has characters outside RFC 6750's b64token");
  }
  if (jwt_ && LooksLikeJwt(token)) {
    auto id = jwt_->Verify(token, now_s);
    if (!id.ok()) return id.status();
    return Identity{id->subject, id->role, "jwt"};
  }
  std::shared_ptr<const std::vector<StaticToken>> tokens;
  if (!options_.tokens_file.empty()) {
    bool check = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (now_s != last_check_s_) {
        last_check_s_ = now_s;
        check = true;
      }
    }
    if (check) ReloadIfChanged().IgnoreError();  // logged there
    std::lock_guard<std::mutex> lock(mu_);
    tokens = tokens_;
  }
  if (tokens != nullptr) {
    if (const StaticToken* t = MatchSecret(*tokens, token)) {
      return Identity{t->principal, t->role, "token"};
    }
  }
  return absl::UnauthenticatedError("unknown or wrong bearer token");
}

}  // namespace vantage::server::auth
