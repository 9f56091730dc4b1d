# vantage_auth: who calls vantaged and what they may do (docs/security.md):
# static and JWT bearer tokens, TLS client certificates, the role table and
# the interceptor that enforces it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBJWT REQUIRED IMPORTED_TARGET GLOBAL libjwt)

add_library(vantage_auth STATIC
  roles.cc
  static_tokens.cc
  jwt_verifier.cc
  authenticator.cc
  gate.cc
  call_peer.cc
)
target_include_directories(vantage_auth PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(vantage_auth PRIVATE ${VANTAGE_WARNINGS})
target_link_libraries(vantage_auth
  PUBLIC vantage_common gRPC::grpc++ absl::status absl::statusor
  PRIVATE PkgConfig::LIBJWT OpenSSL::Crypto nlohmann_json::nlohmann_json spdlog::spdlog)
