// The fixture shared by the tests that start real roleswap processes on loopback
// (process_tests.cpp, security_tests.cpp): a scratch directory per test (kept, and named, when the
// test fails), the loopback configuration in the environment, child processes whose output goes to
// a log there, and their JSON reports.
#pragma once

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "roleswap/transport/process.hpp"

namespace roleswap::transport::testing {

class ProcessFixture : public ::testing::Test {
 protected:
  /// `prefix` names the scratch directories: /tmp/<prefix>-<test>-<pid>.
  explicit ProcessFixture(std::string prefix) : prefix_(std::move(prefix)) {}

  void SetUp() override {
    // Second safety net: anything reading the environment gets the loopback configuration too.
    setenv("CYCLONEDDS_URI", "file://" ROLESWAP_LOOPBACK_XML, 1);
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           (prefix_ + "-" + std::string(info->name()) + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure())
      std::filesystem::remove_all(dir_);
    else
      std::fprintf(stderr, "logs and reports kept in %s\n", dir_.c_str());
  }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  /// Starts `args` with stdout and stderr in `<name>.log`.
  ChildProcess spawn(const std::vector<std::string>& args, const std::string& name) const {
    return ChildProcess(args, path(name + ".log"));
  }
  /// The JSON report `<name>.json`, null when missing or malformed.
  nlohmann::json report(const std::string& name) const {
    std::ifstream in(path(name + ".json"));
    if (!in) return nullptr;
    return nlohmann::json::parse(in, nullptr, false);
  }
  /// A counter of a "reason -> count" object, 0 when absent.
  static std::uint64_t count(const nlohmann::json& reasons, const std::string& reason) {
    return reasons.contains(reason) ? reasons[reason].get<std::uint64_t>() : 0;
  }

  std::filesystem::path dir_;

 private:
  std::string prefix_;
};

}  // namespace roleswap::transport::testing
