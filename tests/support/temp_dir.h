// A fresh temporary directory for one test, removed with everything in it
// when the object goes. Unique per process and call (mkdtemp), so tests may
// run in parallel.
#pragma once

#include <filesystem>
#include <string>

namespace dpba {
namespace test_support {

class ScopedTempDir {
 public:
  // A directory "<prefix>_XXXXXX" in the system's temporary directory;
  // throws std::runtime_error when it cannot be made.
  explicit ScopedTempDir(const std::string& prefix);
  ~ScopedTempDir();
  ScopedTempDir(const ScopedTempDir&) = delete;
  ScopedTempDir& operator=(const ScopedTempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // The path of `name` (which may contain '/') inside the directory.
  std::string File(const std::string& name) const {
    return (path_ / name).string();
  }

 private:
  std::filesystem::path path_;
};

}  // namespace test_support
}  // namespace dpba
