#pragma once
// A fixture with a folder of its own per test: <gtest TempDir>/shakearray_PREFIX_TESTNAME,
// empty at the start and removed at the end. Tests write only there.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <utility>

namespace shakearray {

class TempFolderTest : public ::testing::Test {
 protected:
  explicit TempFolderTest(std::string prefix) : prefix_(std::move(prefix)) {}
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) /
           ("shakearray_" + prefix_ + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path dir_;

 private:
  std::string prefix_;
};

}  // namespace shakearray
