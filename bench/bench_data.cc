#include "bench/bench_data.h"

#include <cstdlib>
#include <filesystem>

namespace stereocell::bench {

std::string DataDir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("STEREOCELL_DATA"); env && *env) {
    return fs::exists(env) ? env : "";
  }
  const fs::path p = fs::path(STEREOCELL_SOURCE_DIR) / ".." / "shared" / "data";
  return fs::exists(p) ? fs::canonical(p).string() : "";
}

}  // namespace stereocell::bench
