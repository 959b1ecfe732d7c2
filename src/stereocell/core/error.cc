#include "stereocell/core/error.h"

#include <cstring>

namespace stereocell {

InvalidInput InvalidInput::InFile(const std::string& path,
                                  const std::string& what) {
  return InvalidInput("'" + path + "': " + what);
}

IoError IoError::Missing(const std::string& path) {
  return IoError("'" + path +
                 "': no such file (check the path and that it is readable)");
}

IoError IoError::CannotRead(const std::string& path, const std::string& why) {
  return IoError("'" + path + "': cannot read: " + why);
}

IoError IoError::CannotWrite(const std::string& path, const std::string& why) {
  return IoError("'" + path + "': cannot write: " + why +
                 " (does the parent folder exist and is it writable?)");
}

ExitCode ExitCodeFor(const std::exception& e) {
  if (dynamic_cast<const InvalidConfiguration*>(&e) != nullptr) {
    return ExitCode::kUsage;
  }
  if (dynamic_cast<const InvalidInput*>(&e) != nullptr ||
      dynamic_cast<const IoError*>(&e) != nullptr) {
    return ExitCode::kBadInput;
  }
  return ExitCode::kFailure;
}

namespace internal {

CheckFailure::CheckFailure(const char* file, int line, const char* condition) {
  const char* base = std::strrchr(file, '/');
  stream_ << "[" << (base != nullptr ? base + 1 : file) << ":" << line
          << "] Check failed: " << condition << ". ";
}

// Throwing from this destructor is the point of the class: the exception
// leaves at the end of the STEREOCELL_CHECK statement.
// NOLINTNEXTLINE(bugprone-exception-escape)
CheckFailure::~CheckFailure() noexcept(false) {
  throw InvalidArgument(stream_.str());
}

}  // namespace internal
}  // namespace stereocell
