// A per-test scratch directory under the temp directory, named after the process and the
// running test, created empty and removed with everything in it at the end.
#pragma once

#include <filesystem>
#include <string>

namespace helmtune::test_support {

class ScratchDir {
 public:
  // <temp>/<prefix>-<pid>-<test name>; <temp>/<prefix>-<pid> outside a test (in
  // SetUpTestSuite). Whatever was left there is removed first.
  explicit ScratchDir(const std::string& prefix);
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path file(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

}  // namespace helmtune::test_support
