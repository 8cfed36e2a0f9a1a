#include "helmtune/test_support/scratch_dir.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <system_error>

namespace helmtune::test_support {

ScratchDir::ScratchDir(const std::string& prefix) {
  std::string name = prefix + "-" + std::to_string(::getpid());
  if (const auto* test = ::testing::UnitTest::GetInstance()->current_test_info()) {
    std::string test_name = test->name();
    std::replace(test_name.begin(), test_name.end(), '/', '_');  // parameterised tests
    name += "-" + test_name;
  }
  path_ = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace helmtune::test_support
