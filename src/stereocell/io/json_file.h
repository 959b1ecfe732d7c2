// Reading the JSON files stereocell is given (matcher configs, objects,
// scenes, cube models, plans, truths, viewer requests).
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace stereocell::io {

// Parses `text`, read from `path` (named in errors). Throws InvalidInput
// when it is not JSON, or nests deeper than kMaxNesting: nlohmann parses
// any depth, but printing the value recurses, and 100 000 '[' (200 KB)
// overflowed the stack while `disparity --matcher-config` named the bad
// value in its error.
nlohmann::json ParseJson(const std::string& text, const std::string& path);

// ReadFile + ParseJson.
nlohmann::json ReadJsonFile(const std::string& path);

}  // namespace stereocell::io
