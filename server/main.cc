// vantaged: the vantage planning service.

#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <pthread.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>

#include "server/auth/static_tokens.h"
#include "server/http/static_dir.h"
#include "server/pipelines/registry.h"
#include "server/server.h"
#include "server/version.h"

int main(int argc, char** argv) {
  vantage::server::ServerOptions o;
  std::string log_level = "info";
  std::string port_file;
  double lease_s = 30;
  int64_t grace_ms = 2000;

  CLI::App app{
      "vantaged - UAV image-acquisition planning service (gRPC API "
      "vantage.v1)"};
  app.add_option("--listen", o.listen,
                 "host:port to serve on (port 0: pick a free one)")
      ->capture_default_str();
  app.add_option("--data-dir", o.data_dir,
                 "directory for the database and scene payloads")
      ->capture_default_str();
  app.add_option(
         "--store", o.store,
         "store: empty or sqlite:PATH or a path (SQLite; default "
         "<data-dir>/vantage.db), or postgresql://user:password@host/db "
         "(shared by replicas; payloads stay in --data-dir)")
      ->envname("VANTAGE_STORE");
  double store_wait_s =
      static_cast<double>(o.store_connect_timeout_ms) / 1000.0;
  app.add_option("--store-connect-seconds", store_wait_s,
                 "how long a start waits for an unreachable PostgreSQL")
      ->capture_default_str();
  app.add_option("--workers", o.workers, "job worker threads")
      ->capture_default_str();
  app.add_option("--max-upload-mb", o.max_upload_mb,
                 "largest accepted scene, MiB")
      ->capture_default_str();
  app.add_option(
         "--lease-seconds", lease_s,
         "job lease; a crashed worker's job is re-run after at most this long")
      ->capture_default_str();
  app.add_option("--max-attempts", o.max_attempts,
                 "attempts before a job whose worker keeps "
                 "dying is FAILED")
      ->capture_default_str();
  app.add_option("--poll-ms", o.poll_ms,
                 "how often the store is looked at for jobs and events of "
                 "other replicas and for expired leases")
      ->capture_default_str();
  app.add_option("--shutdown-grace-ms", grace_ms,
                 "time open calls get on SIGTERM")
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->capture_default_str();
  app.add_option("--port-file", port_file,
                 "write the bound port to this file once serving");
  app.add_option(
         "--max-concurrent-uploads", o.max_concurrent_uploads,
         "uploads received at once; more are refused (RESOURCE_EXHAUSTED)")
      ->capture_default_str();
  double upload_idle_s = static_cast<double>(o.upload_idle_timeout_ms) / 1000.0;
  app.add_option("--upload-idle-seconds", upload_idle_s,
                 "abort an upload that sends nothing for this long")
      ->capture_default_str();
  app.add_option("--min-free-disk-mb", o.min_free_disk_mb,
                 "refuse uploads that would leave less free disk")
      ->capture_default_str();
  app.add_option("--ingest-threads", o.ingest_threads,
                 "threads validating uploaded scenes")
      ->capture_default_str();
  app.add_option("--ingest-memory-mb", o.ingest_memory_mb,
                 "memory budget of scene validation; a scene that needs more "
                 "is refused")
      ->capture_default_str();
  app.add_option("--max-watch-streams", o.max_watch_streams,
                 "open WatchJob streams in total")
      ->capture_default_str();
  app.add_option("--max-watch-streams-per-client", o.max_watch_streams_per_peer,
                 "open WatchJob streams per client host")
      ->capture_default_str();
  double orphan_grace_s = static_cast<double>(o.orphan_grace_ms) / 1000.0;
  app.add_option("--orphan-grace-seconds", orphan_grace_s,
                 "payload files without a scene older than this are moved to "
                 "<data-dir>/quarantine at start")
      ->capture_default_str();
  std::string health_listen;
  app.add_option("--health-listen", health_listen,
                 "also serve grpc.health.v1 alone, in plaintext, on this "
                 "host:port (for probes that cannot speak TLS, such as "
                 "Kubernetes gRPC probes); empty: off");
  // Security (docs/security.md).
  app.add_option("--tls-cert", o.tls_cert, "PEM certificate chain: serve TLS");
  app.add_option("--tls-key", o.tls_key, "PEM private key of --tls-cert");
  app.add_option("--tls-client-ca", o.tls_client_ca,
                 "PEM CA: require client certificates it signed (mTLS)");
  app.add_option("--tls-client-role", o.tls_client_role,
                 "role (viewer, operator, admin) of a client known only by "
                 "its certificate's CN; unset: it must send a token");
  app.add_option("--tokens-file", o.tokens_file,
                 "static bearer tokens, hashed (vantaged hash-token); "
                 "re-read on change and SIGHUP");
  app.add_option("--jwt-issuer", o.jwt_issuer, "accept JWTs with this iss");
  app.add_option("--jwt-key", o.jwt_key_file,
                 "PEM public key (RS256/ES256) or HS256 secret file");
  app.add_option("--jwt-audience", o.jwt_audience,
                 "required aud of JWTs (unset: not checked)");
  app.add_option("--jwt-leeway-seconds", o.jwt_leeway_s,
                 "clock skew accepted on exp and nbf")
      ->capture_default_str();
  app.add_flag("--insecure", o.insecure,
               "allow plaintext or no authentication on a non-loopback "
               "address");
  app.add_flag("--reflection", o.reflection,
               "serve gRPC reflection (needs role viewer with auth on)");
  app.add_option("--quota-uploads", o.quota_uploads,
                 "uploads in progress per principal (0: unlimited)")
      ->capture_default_str();
  app.add_option("--quota-stored-mb", o.quota_stored_mb,
                 "MiB of scenes stored per principal (0: unlimited)")
      ->capture_default_str();
  app.add_option("--quota-queued-jobs", o.quota_queued_jobs,
                 "QUEUED jobs per principal (0: unlimited)")
      ->capture_default_str();
  app.add_option("--quota-watch-streams", o.quota_watch_streams,
                 "open WatchJob streams per principal (0: unlimited)")
      ->capture_default_str();

  app.add_option("--http-listen", o.http_listen,
                 "also serve the REST / OGC API - Processes face on this "
                 "host:port (docs/rest.md; same TLS files and loopback rule "
                 "as --listen; port 0: pick one); empty: off");
  app.add_option("--http-cors-origin", o.http_cors_origin,
                 "browser origins allowed to call the REST face: * or a "
                 "comma-separated list; empty: no CORS");
  std::string http_static_dir;
  CLI::Option* http_static_opt = app.add_option(
      "--http-static-dir", http_static_dir,
      "serve these files (the dashboard's build) at / of the REST face; "
      "default: the installed dashboard (" +
          vantage::server::http::DefaultStaticDirCandidates()
              .installed_rel.string() +
          " from this executable's directory), else the build tree's "
          "clients/dashboard/dist; '' serves no files");
  app.add_option("--http-threads", o.http_threads,
                 "io threads of the REST face (every connection and stream "
                 "is asynchronous)")
      ->capture_default_str();
  double http_header_s = static_cast<double>(o.http_header_timeout_ms) / 1000.0;
  app.add_option("--http-header-timeout-seconds", http_header_s,
                 "close an HTTP connection whose request header has not "
                 "arrived whole within this")
      ->capture_default_str();
  double http_write_s = static_cast<double>(o.http_write_timeout_ms) / 1000.0;
  app.add_option("--http-write-timeout-seconds", http_write_s,
                 "close an HTTP connection whose client takes longer than "
                 "this to take one piece of a response (a whole reply, or "
                 "one chunk of a download or event stream)")
      ->capture_default_str();
  std::string http_port_file;
  app.add_option("--http-port-file", http_port_file,
                 "write the REST face's bound port to this file once serving");

  std::string hash_principal;
  std::string hash_role;
  bool secret_stdin = false;
  CLI::App* hash_token = app.add_subcommand(
      "hash-token",
      "print a --tokens-file line for a principal; the new secret goes to "
      "stderr (or give it on stdin with --secret-stdin)");
  hash_token->add_option("principal", hash_principal, "principal name")
      ->required();
  hash_token->add_option("role", hash_role, "viewer, operator or admin")
      ->required();
  hash_token->add_flag("--secret-stdin", secret_stdin,
                       "read the secret from stdin instead of generating one");

  app.set_version_flag("--version",
                       "vantaged " + vantage::server::VersionString() + " (" +
                           vantage::server::BuildString() + ")");
  bool print_job_types = false;
  app.add_flag("--print-job-types-markdown", print_job_types,
               "print every job type's scene roles and params as Markdown "
               "(docs/job-types.md) and exit");
  CLI11_PARSE(app, argc, argv);
  if (print_job_types) {
    std::fputs(vantage::server::JobTypesMarkdown().c_str(), stdout);
    return 0;
  }
  if (hash_token->parsed()) {
    namespace auth = vantage::server::auth;
    auto role = auth::ParseRole(hash_role);
    if (!role.ok()) {
      std::fprintf(stderr, "%s\n",
                   std::string(role.status().message()).c_str());
      return 64;
    }
    std::string secret;
    if (secret_stdin) {
      secret.assign(std::istreambuf_iterator<char>(std::cin), {});
      while (!secret.empty() &&
             (secret.back() == '\n' || secret.back() == '\r'))
        secret.pop_back();
    } else {
      secret = auth::NewSecret();
    }
    auto line = auth::TokenFileLine(hash_principal, *role, secret);
    if (!line.ok()) {
      std::fprintf(stderr, "%s\n",
                   std::string(line.status().message()).c_str());
      return 64;
    }
    std::printf("%s\n", line->c_str());
    if (!secret_stdin) {
      std::fprintf(stderr,
                   "token for %s (give it to the client; it is not "
                   "stored): %s\n",
                   hash_principal.c_str(), secret.c_str());
    }
    return 0;
  }
  if (http_static_opt->count() > 0) o.http_static_dir = http_static_dir;
  o.upload_idle_timeout_ms = static_cast<int64_t>(upload_idle_s * 1000);
  o.http_header_timeout_ms = static_cast<int64_t>(http_header_s * 1000);
  o.http_write_timeout_ms = static_cast<int64_t>(http_write_s * 1000);
  o.orphan_grace_ms = static_cast<int64_t>(orphan_grace_s * 1000);
  o.store_connect_timeout_ms = static_cast<int64_t>(store_wait_s * 1000);

  auto logger = spdlog::stderr_color_mt("vantaged");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
  spdlog::set_level(spdlog::level::from_str(log_level));
  o.lease_ms = static_cast<int64_t>(lease_s * 1000);

  // Block the stop signals in every thread; main waits for them below.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGHUP);  // re-read the tokens file
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  auto server = vantage::server::VantageServer::Start(o);
  if (!server.ok()) {
    spdlog::critical("cannot start: {}",
                     std::string(server.status().message()));
    return 1;
  }
  // Started once the API serves (VantageServer::Start returns after it
  // does), so SERVING here means the API serves too; before the port file,
  // which tells a supervisor that everything is up. It carries no API and
  // no data, so plaintext on any interface reveals only up/down.
  std::unique_ptr<grpc::Server> health_server;
  if (!health_listen.empty()) {
    grpc::ServerBuilder builder;
    int bound = 0;
    builder.AddListeningPort(health_listen, grpc::InsecureServerCredentials(),
                             &bound);
    health_server = builder.BuildAndStart();
    if (!health_server || bound == 0) {
      spdlog::critical("cannot serve health on {}", health_listen);
      (*server)->Shutdown(0);
      return 1;
    }
    spdlog::info("health (plaintext) on {}", health_listen);
  }
  // The HTTP port file first: a test that sees the gRPC port file may
  // read both.
  for (const auto& [file, port] :
       {std::pair{http_port_file, (*server)->http_port()},
        std::pair{port_file, (*server)->port()}}) {
    if (file.empty()) continue;
    const std::string tmp = file + ".tmp";
    {
      std::ofstream f(tmp);
      f << port << "\n";
    }
    std::rename(tmp.c_str(), file.c_str());
  }
  int sig = 0;
  while (sigwait(&stop_signals, &sig) == 0 && sig == SIGHUP) {
    spdlog::info("received SIGHUP: re-reading credentials");
    (*server)->ReloadCredentials();
  }
  spdlog::info("received {}", sig == SIGTERM ? "SIGTERM" : "SIGINT");
  // NOT_SERVING first: load balancers stop sending before the API closes.
  if (health_server)
    health_server->GetHealthCheckService()->SetServingStatus(false);
  (*server)->Shutdown(grace_ms);
  if (health_server) health_server->Shutdown();
  return 0;
}
