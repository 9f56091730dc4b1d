#pragma once

// Runs test code in a forked child: to stop a process without destructors
// (an unclean stop, as after kill -9) or to run as an unprivileged user.

#include <grp.h>
#include <sys/wait.h>
#include <unistd.h>

#include <functional>
#include <optional>
#include <string>

namespace vantage::testing {

// The uid/gid RunAsUnprivileged switches to when the tests run as root.
inline constexpr uid_t kNobody = 65534;

// Runs fn in a child and returns what it returned (through a pipe), or
// nullopt if the child died without answering. The child ends with _exit,
// so no destructor of the child's objects runs.
inline std::optional<std::string> RunInChild(
    const std::function<std::string()>& fn) {
  int fds[2];
  if (::pipe(fds) != 0) return std::nullopt;
  const pid_t pid = ::fork();
  if (pid < 0) return std::nullopt;
  if (pid == 0) {
    ::close(fds[0]);
    const std::string out = fn();
    size_t done = 0;
    while (done < out.size()) {
      const ssize_t w = ::write(fds[1], out.data() + done, out.size() - done);
      if (w <= 0) break;
      done += static_cast<size_t>(w);
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0) out.append(buf, n);
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!WIFEXITED(status)) return std::nullopt;
  return out;
}

// Runs fn in a child without root's power to ignore permission bits: as
// uid/gid kNobody when the tests run as root (they do in CI containers),
// else as the current user. Returns "SKIP: ..." if privileges cannot be
// dropped.
inline std::optional<std::string> RunAsUnprivileged(
    const std::function<std::string()>& fn) {
  return RunInChild([&]() -> std::string {
    if (::geteuid() == 0 &&
        (::setgroups(0, nullptr) != 0 || ::setgid(kNobody) != 0 ||
         ::setuid(kNobody) != 0)) {
      return "SKIP: cannot drop root privileges";
    }
    return fn();
  });
}

}  // namespace vantage::testing
