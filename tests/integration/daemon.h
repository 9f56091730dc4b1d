#pragma once

// Starts a real vantaged on 127.0.0.1 with a port it picks itself (port 0,
// reported through --port-file) and a data dir in a temp dir; kills it on
// destruction. Used by every integration test.

#include <fcntl.h>
#include <grpcpp/grpcpp.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"

namespace vantage::testing {

class Daemon {
 public:
  // `files` prefixes the port file and logs (default: the data dir; replicas
  // sharing one data dir each need their own).
  Daemon(std::string data_dir, std::vector<std::string> extra_args = {},
         std::string files = "")
      : data_dir_(std::move(data_dir)),
        extra_(std::move(extra_args)),
        files_(files.empty() ? data_dir_ : std::move(files)) {}
  ~Daemon() { Kill(); }
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Spawns vantaged and waits until it serves (health SERVING). Returns
  // false if it exited or did not come up within 20 s.
  bool Start() {
    const std::string port_file = files_ + ".port";
    ::unlink(port_file.c_str());
    log_path_ = files_ + ".log." + std::to_string(++starts_);
    std::vector<std::string> args = {binary_,      "--listen",    "127.0.0.1:0",
                                     "--data-dir", data_dir_,     "--port-file",
                                     port_file,    "--log-level", "debug"};
    args.insert(args.end(), extra_.begin(), extra_.end());
    pid_ = ::fork();
    if (pid_ == 0) {
      if (file_size_limit_ > 0) {
        // A full disk without a mount: every write past the limit fails
        // with EFBIG (SIGXFSZ ignored; both survive exec).
        ::signal(SIGXFSZ, SIG_IGN);
        const rlimit lim{static_cast<rlim_t>(file_size_limit_),
                         static_cast<rlim_t>(file_size_limit_)};
        if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) ::_exit(126);
      }
      const int fd =
          ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 2);
      ::dup2(fd, 1);
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exit_status_ = status;
        pid_ = -1;
        return false;
      }
      std::ifstream pf(port_file);
      int port = 0;
      if (pf >> port && port > 0) {
        port_ = port;
        if (Healthy()) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

  bool Healthy() {
    auto stub = grpc::health::v1::Health::NewStub(Channel());
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::seconds(2));
    grpc::health::v1::HealthCheckRequest req;
    grpc::health::v1::HealthCheckResponse resp;
    return stub->Check(&ctx, req, &resp).ok() &&
           resp.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  }

  // SIGKILL: a crash, nothing flushed or closed.
  void Kill() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    exit_status_ = status;
    pid_ = -1;
  }

  // SIGTERM and wait; returns the exit code (or -1 if it had to be killed).
  int Terminate(std::chrono::seconds timeout = std::chrono::seconds(20)) {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        exit_status_ = status;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    Kill();
    return -1;
  }

  // The executable of the next Start() (default: the built vantaged), e.g.
  // a copy in an install layout.
  void set_binary(std::string path) { binary_ = std::move(path); }
  // RLIMIT_FSIZE of the next Start()ed vantaged, bytes (0: unlimited).
  void set_file_size_limit(int64_t bytes) { file_size_limit_ = bytes; }
  // SIGSTOP / SIGCONT and the like.
  void Signal(int sig) {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  pid_t pid() const { return pid_; }
  // The credentials of Channel() (and of the health probe in Start):
  // plaintext unless set, e.g. TLS for a daemon started with --tls-cert.
  void set_credentials(std::shared_ptr<grpc::ChannelCredentials> creds) {
    creds_ = std::move(creds);
  }

  std::shared_ptr<grpc::Channel> Channel() const {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(64 << 20);
    return grpc::CreateCustomChannel(
        "127.0.0.1:" + std::to_string(port_),
        creds_ ? creds_ : grpc::InsecureChannelCredentials(), args);
  }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int exit_status() const { return exit_status_; }
  std::string Log() const {
    std::ifstream in(log_path_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  std::string data_dir_;
  std::vector<std::string> extra_;
  std::string files_;
  std::string binary_ = VANTAGED_PATH;
  pid_t pid_ = -1;
  int port_ = 0;
  int starts_ = 0;
  int exit_status_ = 0;
  int64_t file_size_limit_ = 0;
  std::string log_path_;
  std::shared_ptr<grpc::ChannelCredentials> creds_;
};

}  // namespace vantage::testing
