#include "stereocell/io/json_file.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"

namespace stereocell::io {

nlohmann::json ParseJson(const std::string& text, const std::string& path) {
  RequireShallow(text, path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InvalidInput::InFile(path,
                               std::string("is not JSON: ") + e.what());
  }
}

nlohmann::json ReadJsonFile(const std::string& path) {
  return ParseJson(ReadFile(path), path);
}

}  // namespace stereocell::io
