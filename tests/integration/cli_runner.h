#pragma once

// Runs the `vantage` CLI binary against a vantaged, for integration tests.

#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "tests/integration/client.h"
#include "tests/integration/daemon.h"

namespace vantage::testing {

struct CliRun {
  int code = -1;
  std::string out;
  std::string err;
  // Both, for messages that may go either way.
  std::string all() const { return out + err; }
};

// Runs the CLI binary with VANTAGE_SERVER=server; stdout and stderr apart.
inline CliRun Cli(const std::string& server, const std::string& args) {
  char err_path[] = "/tmp/vantage-cli-stderr-XXXXXX";
  const int fd = ::mkstemp(err_path);
  ::close(fd);
  const std::string cmd = "VANTAGE_SERVER=" + server + " " + VANTAGE_CLI_PATH +
                          " " + args + " 2>" + err_path + " </dev/null";
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = ReadFile(err_path);
  ::unlink(err_path);
  return r;
}

inline std::string LastLine(const std::string& s) {
  std::string t = s;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  return t.substr(t.rfind('\n') + 1);
}

}  // namespace vantage::testing
