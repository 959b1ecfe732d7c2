// Logging to stderr through spdlog. Warnings go here only when the same
// problem is also reported in a return value or summary.
#pragma once

#include <spdlog/spdlog.h>

namespace stereocell {

enum class LogLevel { kQuiet, kNormal, kVerbose };

// Sets the level of the process-wide logger ("stereocell", stderr).
void SetLogLevel(LogLevel level);

}  // namespace stereocell
