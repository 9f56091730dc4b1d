#pragma once

// The fixture of the integration tests: a real vantaged on a temp data dir
// and a client of it; its log is printed when a test fails.

#include <gtest/gtest.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "tests/integration/client.h"
#include "tests/integration/daemon.h"
#include "tests/support/temp_dir.h"

namespace vantage::testing {

class DaemonTest : public ::testing::Test {
 protected:
  void StartDaemon(std::vector<std::string> args = {}) {
    daemon_ = std::make_unique<Daemon>(dir_.File("data"), std::move(args));
    ASSERT_TRUE(daemon_->Start()) << daemon_->Log();
    client_ = std::make_unique<Client>(daemon_->Channel());
  }
  void TearDown() override {
    if (HasFailure() && daemon_)
      std::cerr << "--- vantaged log ---\n" << daemon_->Log();
  }

  TempDir dir_;
  std::unique_ptr<Daemon> daemon_;
  std::unique_ptr<Client> client_;
};

}  // namespace vantage::testing
