#include "stereocell/core/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace stereocell {

void SetLogLevel(LogLevel level) {
  auto logger = spdlog::get("stereocell");
  if (!logger) {
    logger = spdlog::stderr_color_mt("stereocell");
    logger->set_pattern("%^%l%$: %v");
    spdlog::set_default_logger(logger);
  }
  switch (level) {
    case LogLevel::kQuiet:
      logger->set_level(spdlog::level::err);
      break;
    case LogLevel::kNormal:
      logger->set_level(spdlog::level::info);
      break;
    case LogLevel::kVerbose:
      logger->set_level(spdlog::level::debug);
      break;
  }
}

}  // namespace stereocell
