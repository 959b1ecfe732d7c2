#include "apps/stereocell/viewer_api.h"

#include "stereocell/core/error.h"
#include "stereocell/io/json_file.h"

#include <nlohmann/json.hpp>

#include <filesystem>

namespace stereocell::cli {

std::string InsideRunFolder(const std::string& root,
                            const std::string& relative) {
  namespace fs = std::filesystem;
  if (relative.empty() || relative[0] == '/' ||
      relative.find('\0') != std::string::npos) {
    return "";
  }
  for (const auto& part : fs::path(relative)) {
    if (part == "..") return "";
  }
  std::error_code ec;
  const fs::path base = fs::canonical(root, ec);
  if (ec) return "";
  const fs::path full = fs::weakly_canonical(base / relative, ec);
  if (ec) return "";
  const auto rel = full.lexically_relative(base);
  if (rel.empty() || *rel.begin() == "..") return "";
  return full.string();
}

int ParseDisparityRequest(const std::string& text,
                          stereo::MatcherSpec* spec,
                          std::string* error) {
  nlohmann::json body;
  try {
    body = io::ParseJson(text, "the body");
  } catch (const InvalidInput& e) {
    *error = e.what();
    return 400;
  }
  if (!body.is_object()) {
    *error = "the body must be a JSON object";
    return 400;
  }
  try {
    *spec = stereo::MatcherSpecFromJson(body, "the request");
    if (spec->range.num_disparities < 1 || spec->range.num_disparities > 512) {
      *error = "num_disparities must be 1 to 512";
      return 422;
    }
    if (spec->range.min_disparity < -256 || spec->range.min_disparity > 512) {
      *error = "min_disparity must be -256 to 512";
      return 422;
    }
    stereo::MakeMatcher(*spec);  // checks every setting
  } catch (const Error& e) {
    *error = e.what();
    return 422;
  }
  return 200;
}

}  // namespace stereocell::cli
