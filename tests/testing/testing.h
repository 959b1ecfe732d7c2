// Shared test helpers: where the real data lives, temporary folders.
#pragma once

#include <gtest/gtest.h>

#include <string>

namespace stereocell::testing {

// The real-data folder: $STEREOCELL_DATA, else <source>/../shared/data.
// Empty when neither exists.
std::string DataDir();

// A fresh empty folder under the system temp dir, removed on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const {
    return path_ + "/" + name;
  }

 private:
  std::string path_;
};

// Path of the built CLI (for subprocess tests).
std::string CliPath();

// The project's source folder.
std::string SourceDir();

}  // namespace stereocell::testing

// Skips the current test, visibly, when `subdir` of the data folder is
// missing; otherwise sets `var` to its full path.
#define STEREOCELL_REQUIRE_DATA(var, subdir)                             \
  const std::string var = ::stereocell::testing::DataDir() + "/" subdir; \
  if (::stereocell::testing::DataDir().empty() ||                        \
      !std::filesystem::exists(var)) {                                   \
    GTEST_SKIP() << "real data not found: " << var                       \
                 << " (set STEREOCELL_DATA to the shared data folder)";  \
  }
