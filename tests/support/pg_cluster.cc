#include "tests/support/pg_cluster.h"

#include <netinet/in.h>
#include <pwd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <pqxx/pqxx>
#include <sstream>

namespace vantage::testing {

namespace fs = std::filesystem;

namespace {

std::unique_ptr<PgCluster>& Shared() {
  static std::unique_ptr<PgCluster> cluster;
  return cluster;
}

std::string FindBin() {
  if (const char* env = std::getenv("VANTAGE_PG_BIN"); env && *env) return env;
  std::string best;
  int best_version = -1;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/usr/lib/postgresql", ec)) {
    const int v = std::atoi(e.path().filename().c_str());
    if (v > best_version && fs::exists(e.path() / "bin" / "initdb", ec)) {
      best_version = v;
      best = (e.path() / "bin").string();
    }
  }
  return best;
}

// A port the kernel just handed out on 127.0.0.1 (free unless someone takes
// it in the next milliseconds).
int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof(a);
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0) {
    port = ntohs(a.sin_port);
  }
  ::close(fd);
  return port;
}

std::string Tail(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  return s.size() > 2000 ? s.substr(s.size() - 2000) : s;
}

// $VANTAGE_PG_OPTIONS: more server options for a run by hand, e.g.
// "-c shared_preload_libraries=pg_stat_statements" to see where a test's
// time goes.
std::string ExtraOptions() {
  const char* env = std::getenv("VANTAGE_PG_OPTIONS");
  return env != nullptr ? env : "";
}

}  // namespace

absl::StatusOr<std::unique_ptr<PgCluster>> PgCluster::Create() {
  std::unique_ptr<PgCluster> c(new PgCluster());
  c->bin_ = FindBin();
  if (c->bin_.empty()) {
    return absl::FailedPreconditionError(
        "PostgreSQL server binaries not found (/usr/lib/postgresql/*/bin or "
        "$VANTAGE_PG_BIN): run scripts/install-deps (package postgresql)");
  }
  std::string tmpl = (fs::temp_directory_path() / "vantage-pg-XXXXXX").string();
  if (::mkdtemp(tmpl.data()) == nullptr) {
    return absl::InternalError("mkdtemp failed");
  }
  c->dir_ = tmpl;
  if (::geteuid() == 0) {
    const passwd* pw = ::getpwnam("postgres");
    if (pw == nullptr) {
      return absl::FailedPreconditionError(
          "running as root but there is no `postgres` user to run "
          "PostgreSQL as (the postgresql package creates it)");
    }
    if (::chown(c->dir_.c_str(), pw->pw_uid, pw->pw_gid) != 0) {
      return absl::InternalError("cannot chown the cluster dir to postgres");
    }
    c->as_postgres_ = "runuser -u postgres -- ";
  }
  absl::Status s = c->Run(c->as_postgres_ + c->bin_ + "/initdb -D " + c->dir_ +
                          "/data -U postgres -A trust -E UTF8 --locale=C "
                          "--no-sync > " +
                          c->dir_ + "/initdb.log 2>&1");
  if (!s.ok()) {
    return absl::InternalError(std::string(s.message()) + "\n" +
                               Tail(c->dir_ + "/initdb.log"));
  }
  c->port_ = FreePort();
  if (absl::Status st = c->Start(); !st.ok()) return st;
  return c;
}

PgCluster::~PgCluster() {
  if (running_) {
    Run(as_postgres_ + bin_ + "/pg_ctl -D " + dir_ +
        "/data -m immediate -w stop > /dev/null 2>&1")
        .IgnoreError();
  }
  std::error_code ec;
  if (!dir_.empty()) fs::remove_all(dir_, ec);
}

absl::Status PgCluster::Run(const std::string& command) const {
  const int rc = std::system(command.c_str());
  if (rc != 0) {
    return absl::InternalError("command failed (" + std::to_string(rc) +
                               "): " + command);
  }
  return absl::OkStatus();
}

std::string PgCluster::Url(const std::string& db) const {
  return "postgresql://postgres@127.0.0.1:" + std::to_string(port_) + "/" + db;
}

absl::Status PgCluster::Start() {
  const std::string log = dir_ + "/server.log";
  absl::Status s = Run(
      as_postgres_ + bin_ + "/pg_ctl -D " + dir_ + "/data -l " + log +
      " -w -t 60 -o \"-p " + std::to_string(port_) + " -k " + dir_ +
      " -c listen_addresses=127.0.0.1 -c fsync=off -c synchronous_commit=off "
      "-c full_page_writes=off -c max_connections=300 " +
      ExtraOptions() + "\" start > /dev/null 2>&1");
  if (!s.ok()) {
    return absl::InternalError(std::string(s.message()) + "\n" + Tail(log));
  }
  running_ = true;
  return absl::OkStatus();
}

absl::Status PgCluster::Stop() {
  absl::Status s = Run(as_postgres_ + bin_ + "/pg_ctl -D " + dir_ +
                       "/data -m fast -w -t 60 stop > /dev/null 2>&1");
  if (s.ok()) running_ = false;
  return s;
}

absl::Status PgCluster::Restart() {
  if (absl::Status s = Stop(); !s.ok()) return s;
  return Start();
}

absl::StatusOr<std::string> PgCluster::Query(const std::string& db,
                                             const std::string& sql) {
  try {
    pqxx::connection c(Url(db));
    pqxx::nontransaction t(c);
    const pqxx::result r = t.exec(sql);
    if (r.empty() || r[0].empty() || r[0][0].is_null()) return std::string();
    return std::string(r[0][0].c_str());
  } catch (const std::exception& e) {
    return absl::InternalError(std::string("query failed: ") + e.what());
  }
}

absl::StatusOr<std::string> PgCluster::CreateDatabase() {
  const std::string name =
      "test_" + std::to_string(::getpid()) + "_" + std::to_string(next_db_++);
  auto r = Query("postgres", "CREATE DATABASE " + name + " TEMPLATE template0");
  if (!r.ok()) return r.status();
  return name;
}

absl::Status PgCluster::DropDatabase(const std::string& name) {
  return Query("postgres", "DROP DATABASE IF EXISTS " + name + " WITH (FORCE)")
      .status();
}

PgCluster& SharedPgCluster() { return *Shared(); }

void PgClusterEnvironment::SetUp() {
  auto c = PgCluster::Create();
  // Fail, never skip: without the cluster every PostgreSQL test would pass
  // vacuously.
  if (!c.ok()) {
    std::fprintf(stderr, "cannot start a PostgreSQL cluster: %s\n",
                 std::string(c.status().message()).c_str());
    std::abort();
  }
  Shared() = *std::move(c);
}

void PgClusterEnvironment::TearDown() { Shared().reset(); }

}  // namespace vantage::testing
