#include "stereocell/io/file_util.h"

#include "stereocell/core/error.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <glob.h>
#include <sstream>
#include <system_error>
#include <unistd.h>

namespace stereocell::io {
namespace fs = std::filesystem;

void RequireReadableFile(const std::string& path) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw IoError::Missing(path);
  if (fs::is_directory(status)) {
    throw InvalidInput::InFile(path, "is a folder, expected a file");
  }
  if (fs::file_size(path, ec) == 0 && !ec) {
    throw InvalidInput::InFile(path, "file is empty");
  }
  if (access(path.c_str(), R_OK) != 0) {
    throw IoError::CannotRead(path, std::generic_category().message(errno));
  }
}

std::vector<std::string> ExpandGlob(const std::string& pattern) {
  glob_t result{};
  const int rc = glob(pattern.c_str(), GLOB_NOSORT, nullptr, &result);
  std::vector<std::string> paths;
  if (rc == 0) {
    for (std::size_t i = 0; i < result.gl_pathc; ++i) {
      if (fs::is_regular_file(result.gl_pathv[i])) {
        paths.emplace_back(result.gl_pathv[i]);
      }
    }
  }
  globfree(&result);
  if (paths.empty()) {
    throw InvalidInput("'" + pattern +
                       "': matches no file (quote the pattern so the shell "
                       "passes it unexpanded, and check the folder)");
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

void MakeDirectories(const std::string& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw IoError::CannotWrite(dir, "cannot create folder: " + ec.message());
  }
}

void WriteAtomically(const std::string& path,
                     const std::function<void(const std::string&)>& write) {
  static std::atomic<int> counter{0};
  const fs::path target(path);
  fs::path parent = target.parent_path();
  if (parent.empty()) parent = ".";
  if (!fs::is_directory(parent)) {
    throw IoError::CannotWrite(
        path, "folder '" + parent.string() + "' does not exist");
  }
  std::ostringstream name;
  name << "." << target.stem().string() << ".tmp" << getpid() << "_"
       << counter++ << target.extension().string();
  const fs::path temp = parent / name.str();
  try {
    write(temp.string());
  } catch (...) {
    std::error_code ec;
    fs::remove(temp, ec);
    throw;
  }
  std::error_code ec;
  if (!fs::exists(temp, ec)) {
    throw IoError::CannotWrite(path, "the writer produced no file");
  }
  fs::rename(temp, target, ec);
  if (ec) {
    fs::remove(temp, ec);
    throw IoError::CannotWrite(path, ec.message());
  }
}

void WriteFileAtomically(const std::string& path, const std::string& bytes) {
  WriteAtomically(path, [&](const std::string& temp) {
    std::ofstream out(temp, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw IoError::CannotWrite(path, "write failed");
  });
}

std::string ReadFile(const std::string& path) {
  RequireReadableFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw IoError::CannotRead(path, std::generic_category().message(errno));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace stereocell::io
