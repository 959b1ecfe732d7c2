#include "tests/testing/testing.h"

#include <cstdlib>
#include <filesystem>
#include <unistd.h>

namespace stereocell::testing {
namespace fs = std::filesystem;

std::string DataDir() {
  if (const char* env = std::getenv("STEREOCELL_DATA"); env && *env) {
    return fs::exists(env) ? std::string(env) : std::string();
  }
  const fs::path candidate =
      fs::path(STEREOCELL_SOURCE_DIR) / ".." / "shared" / "data";
  if (fs::exists(candidate)) return fs::canonical(candidate).string();
  return {};
}

TempDir::TempDir() {
  std::string pattern =
      (fs::temp_directory_path() / "stereocell_test_XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    ADD_FAILURE() << "mkdtemp failed";
  }
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::string CliPath() { return STEREOCELL_BINARY_DIR "/stereocell"; }

std::string SourceDir() { return STEREOCELL_SOURCE_DIR; }

}  // namespace stereocell::testing
