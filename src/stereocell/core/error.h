// Error types and checks: the project's one error policy.
//
// - Broken preconditions inside the library: STEREOCELL_CHECK(cond) << "..."
//   throws InvalidArgument with a "[file.cc:123]" prefix. It never aborts, so
//   a long-running process (the web viewer) survives a bad request.
// - Bad input data and I/O: throw InvalidInput / IoError, from one place per
//   format, with the path and what was expected and found.
// - Expected algorithmic outcomes (calibration did not converge, no board)
//   are results in a Summary, not exceptions.
//
// At the CLI boundary each class maps to an exit code (see ExitCodeFor).
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace stereocell {

// Base of every error the project throws on purpose.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A caller broke a documented precondition (a programming error).
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

// An options struct failed its Check(), or a user-given setting is
// malformed: a usage error at the CLI (exit 2).
class InvalidConfiguration : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

// The data a user gave is malformed, inconsistent or unusable.
class InvalidInput : public Error {
 public:
  using Error::Error;
  // "'<path>': <what>".
  static InvalidInput InFile(const std::string& path, const std::string& what);
};

// A file could not be read or written.
class IoError : public Error {
 public:
  using Error::Error;
  static IoError Missing(const std::string& path);
  static IoError CannotRead(const std::string& path, const std::string& why);
  static IoError CannotWrite(const std::string& path, const std::string& why);
};

// An iterative method did not reach a usable answer.
class NotConverged : public Error {
 public:
  using Error::Error;
};

// A feature or format variant that the project does not handle.
class Unsupported : public Error {
 public:
  using Error::Error;
};

// Process exit codes of the CLI contract.
enum class ExitCode : int {
  kOk = 0,
  kFailure = 1,
  kUsage = 2,
  kBadInput = 3,
};

// Exit code for an exception caught at the CLI boundary.
ExitCode ExitCodeFor(const std::exception& e);

namespace internal {

// Collects a message with operator<< and throws InvalidArgument when it is
// destroyed at the end of the full expression.
class CheckFailure {
 public:
  CheckFailure(const char* file, int line, const char* condition);
  CheckFailure(const CheckFailure&) = delete;
  CheckFailure& operator=(const CheckFailure&) = delete;
  // NOLINTNEXTLINE(bugprone-exception-escape): throws by design.
  [[noreturn]] ~CheckFailure() noexcept(false);

  template <typename T>
  CheckFailure& operator<<(const T& value) {
    stream_ << value;
    return *this;
  }

 private:
  std::ostringstream stream_;
};

}  // namespace internal
}  // namespace stereocell

// Throws stereocell::InvalidArgument("[file.cc:L] Check failed: cond. msg")
// when cond is false. Extra context streams in: STEREOCELL_CHECK(x > 0) << x;
#define STEREOCELL_CHECK(condition) \
  if (condition) {                  \
  } else                            \
    ::stereocell::internal::CheckFailure(__FILE__, __LINE__, #condition)
