// Every disparity matcher behind one interface, chosen by name, with its
// settings from JSON (a --matcher-config file, the tuner, the web viewer).
//
// Names: "sgm" (ours), "opencv-bm", "opencv-sgbm", "opencv-sgbm3way",
// "opencv-hh", "opencv-hh4", "opencv-sgbm3way-tuned". A matcher config file
// is one JSON object:
//   {"matcher": "opencv-sgbm3way", "min_disparity": 0,
//    "num_disparities": 128, "wls": false,
//    "settings": {"block_size": 5, ...}}
// where every key is optional and "settings" overrides the named matcher's
// defaults key by key (MatcherSettings lists them with their values).
#pragma once

#include "stereocell/stereo/disparity.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace stereocell::stereo {

struct MatcherSpec {
  std::string name = "sgm";
  DisparityRange range{0, 128};
  bool wls = false;  // OpenCV matchers only: WLS post-filter
  nlohmann::json settings = nlohmann::json::object();
};

class Matcher {
 public:
  virtual ~Matcher() = default;
  // The left disparity map (CV_32F, NaN invalid) of a rectified 8-bit
  // pair. `confidence` (may be null) receives CV_8U, 0 = not measured and
  // higher = surer: sgm its uniqueness margin (0 where it filled), OpenCV
  // matchers 255 where valid, with WLS the filter's confidence map.
  virtual cv::Mat Compute(const cv::Mat& left,
                          const cv::Mat& right,
                          cv::Mat* confidence = nullptr) = 0;
};

// The names MakeMatcher knows.
const std::vector<std::string>& MatcherNames();

// Throws InvalidConfiguration naming the matcher, the setting and the rule
// for an unknown name, an unknown or mistyped setting, or a value outside
// its range.
std::unique_ptr<Matcher> MakeMatcher(const MatcherSpec& spec);

// Every setting of spec's matcher with the value it will run with
// (defaults with spec.settings applied); throws as MakeMatcher.
nlohmann::json MatcherSettings(const MatcherSpec& spec);

// A spec from a matcher config object; `source` names it in errors
// (InvalidInput for a malformed object or a wrong type).
MatcherSpec MatcherSpecFromJson(const nlohmann::json& json,
                                const std::string& source);
nlohmann::json MatcherSpecToJson(const MatcherSpec& spec);

// Reads a matcher config file (InvalidInput naming the file on bad JSON).
MatcherSpec ReadMatcherConfig(const std::string& path);

}  // namespace stereocell::stereo
