// Running the `catmull` command from tests, and a scratch folder per test.
#pragma once

#include <filesystem>
#include <string>

namespace catmull::test {

struct RunResult {
  int exit_code = -1;  // -1: did not start or did not exit normally
  std::string out;     // stdout and stderr together
};

// Runs `command` through the shell, capturing stdout and stderr together.
RunResult run_shell(const std::string& command);

// A fresh folder under the system temp dir, named for `prefix`, the process
// and the running gtest test; removed again on destruction.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& prefix);
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

}  // namespace catmull::test
