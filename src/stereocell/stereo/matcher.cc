#include "stereocell/stereo/matcher.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/json_file.h"
#include "stereocell/stereo/opencv_matcher.h"
#include "stereocell/stereo/sgm.h"

#include <set>
#include <utility>

namespace stereocell::stereo {
namespace {

// Reads settings from `in` (when given) and writes the resulting values to
// `out` (when given), one field at a time; Finish() rejects keys that no
// field took.
class SettingsVisitor {
 public:
  SettingsVisitor(std::string matcher,
                  const nlohmann::json* in,
                  nlohmann::json* out)
      : matcher_(std::move(matcher)), in_(in), out_(out) {}

  void operator()(const char* key, int* value) {
    if (const nlohmann::json* j = Find(key)) {
      if (!j->is_number_integer()) Fail(key, "an integer", *j);
      *value = j->get<int>();
    }
    if (out_ != nullptr) (*out_)[key] = *value;
  }
  void operator()(const char* key, double* value) {
    if (const nlohmann::json* j = Find(key)) {
      if (!j->is_number()) Fail(key, "a number", *j);
      *value = j->get<double>();
    }
    if (out_ != nullptr) (*out_)[key] = *value;
  }
  void operator()(const char* key, bool* value) {
    if (const nlohmann::json* j = Find(key)) {
      if (!j->is_boolean()) Fail(key, "true or false", *j);
      *value = j->get<bool>();
    }
    if (out_ != nullptr) (*out_)[key] = *value;
  }
  template <class E>
  void Enum(const char* key,
            E* value,
            const std::vector<std::pair<std::string, E>>& names) {
    std::string known;
    for (const auto& [name, e] : names) {
      if (!known.empty()) known += ", ";
      known += name;
    }
    if (const nlohmann::json* j = Find(key)) {
      bool found = false;
      if (j->is_string()) {
        for (const auto& [name, e] : names) {
          if (name == j->get<std::string>()) {
            *value = e;
            found = true;
          }
        }
      }
      if (!found) Fail(key, "one of " + known, *j);
    }
    if (out_ != nullptr) {
      for (const auto& [name, e] : names) {
        if (e == *value) (*out_)[key] = name;
      }
    }
  }

  void Finish() const {
    if (in_ == nullptr) return;
    for (const auto& [key, value] : in_->items()) {
      if (used_.count(key) == 0) {
        std::string known;
        for (const auto& k : visited_) {
          if (!known.empty()) known += ", ";
          known += k;
        }
        std::string message = "matcher '";
        message += matcher_;
        message += "' has no setting '";
        message += key;
        message += "' (settings: ";
        message += known;
        message += ")";
        throw InvalidConfiguration(message);
      }
    }
  }

 private:
  const nlohmann::json* Find(const char* key) {
    visited_.emplace_back(key);
    if (in_ == nullptr || !in_->contains(key)) return nullptr;
    used_.insert(key);
    return &(*in_)[key];
  }
  [[noreturn]] void Fail(const char* key,
                         const std::string& rule,
                         const nlohmann::json& j) const {
    throw InvalidConfiguration("matcher '" + matcher_ + "': setting '" + key +
                               "' must be " + rule + ", got " + j.dump());
  }

  std::string matcher_;
  const nlohmann::json* in_;
  nlohmann::json* out_;
  std::set<std::string> used_;
  std::vector<std::string> visited_;
};

void Visit(SettingsVisitor& v, SgmOptions* o) {
  v("census_width", &o->census_width);
  v("census_height", &o->census_height);
  v("p1", &o->p1);
  v("p2", &o->p2);
  v("p2_intensity_scale", &o->p2_intensity_scale);
  v("paths", &o->paths);
  v("uniqueness", &o->uniqueness);
  v("lr_max_diff", &o->lr_max_diff);
  v("speckle_window", &o->speckle_window);
  v("speckle_range", &o->speckle_range);
  v("subpixel", &o->subpixel);
  v("fill_holes", &o->refine.fill_holes);
  v.Enum<FillMethod>("fill_method",
                     &o->refine.fill_method,
                     {{"scanline", FillMethod::kScanline},
                      {"eight-directions", FillMethod::kEightDirections}});
  v("fill_max_ray_px", &o->refine.fill_max_ray_px);
  v("median_size", &o->refine.median_size);
  v("use_simd", &o->use_simd);
  v("threads", &o->threads);
}

void Visit(SettingsVisitor& v, OpenCvSgbmOptions* o) {
  v.Enum<OpenCvSgbmMode>("mode",
                         &o->mode,
                         {{"sgbm", OpenCvSgbmMode::kSgbm},
                          {"sgbm3way", OpenCvSgbmMode::kSgbm3Way},
                          {"hh", OpenCvSgbmMode::kHH},
                          {"hh4", OpenCvSgbmMode::kHH4}});
  v("block_size", &o->block_size);
  v("p1", &o->p1);
  v("p2", &o->p2);
  v("uniqueness_ratio", &o->uniqueness_ratio);
  v("speckle_window", &o->speckle_window);
  v("speckle_range", &o->speckle_range);
  v("disp12_max_diff", &o->disp12_max_diff);
  v("pre_filter_cap", &o->pre_filter_cap);
  v("gray", &o->gray);
  v("pad_left", &o->pad_left);
  v("wls_lambda", &o->wls.lambda);
  v("wls_sigma", &o->wls.sigma);
}

void Visit(SettingsVisitor& v, OpenCvBmOptions* o) {
  v("block_size", &o->block_size);
  v("pre_filter_cap", &o->pre_filter_cap);
  v("texture_threshold", &o->texture_threshold);
  v("uniqueness_ratio", &o->uniqueness_ratio);
  v("speckle_window", &o->speckle_window);
  v("speckle_range", &o->speckle_range);
  v("disp12_max_diff", &o->disp12_max_diff);
  v("pad_left", &o->pad_left);
  v("wls_lambda", &o->wls.lambda);
  v("wls_sigma", &o->wls.sigma);
}

class SgmAdapter : public Matcher {
 public:
  explicit SgmAdapter(const SgmOptions& o) : matcher_(o) {}
  cv::Mat Compute(const cv::Mat& left,
                  const cv::Mat& right,
                  cv::Mat* confidence) override {
    return matcher_.Compute(left, right, confidence);
  }

 private:
  SgmMatcher matcher_;
};

class OpenCvSgbmAdapter : public Matcher {
 public:
  explicit OpenCvSgbmAdapter(const OpenCvSgbmOptions& o) : options_(o) {}
  cv::Mat Compute(const cv::Mat& left,
                  const cv::Mat& right,
                  cv::Mat* confidence) override {
    return ComputeOpenCvSgbm(options_, left, right, confidence);
  }

 private:
  OpenCvSgbmOptions options_;
};

class OpenCvBmAdapter : public Matcher {
 public:
  explicit OpenCvBmAdapter(const OpenCvBmOptions& o) : options_(o) {}
  cv::Mat Compute(const cv::Mat& left,
                  const cv::Mat& right,
                  cv::Mat* confidence) override {
    return ComputeOpenCvBm(options_, left, right, confidence);
  }

 private:
  OpenCvBmOptions options_;
};

// Builds the options of spec's matcher and hands them to `use`.
template <class Use>
auto WithOptions(const MatcherSpec& spec, nlohmann::json* out, Use use) {
  if (!spec.settings.is_object()) {
    throw InvalidConfiguration("matcher '" + spec.name +
                               "': settings must be a JSON object");
  }
  SettingsVisitor v(spec.name, &spec.settings, out);
  if (spec.name == "sgm") {
    if (spec.wls) {
      throw InvalidConfiguration(
          "matcher 'sgm' has no WLS filter (it fills and median-filters "
          "its own output); --wls is for the opencv-* matchers");
    }
    SgmOptions o;
    o.range = spec.range;
    Visit(v, &o);
    v.Finish();
    CheckOptionsOrThrow(o);
    return use(std::unique_ptr<Matcher>(new SgmAdapter(o)));
  }
  if (spec.name == "opencv-bm") {
    OpenCvBmOptions o;
    o.range = spec.range;
    o.wls.enabled = spec.wls;
    Visit(v, &o);
    v.Finish();
    CheckOptionsOrThrow(o);
    return use(std::unique_ptr<Matcher>(new OpenCvBmAdapter(o)));
  }
  if (IsOpenCvSgbmPreset(spec.name)) {
    OpenCvSgbmOptions o = OpenCvPreset(spec.name, spec.range);
    o.wls.enabled = spec.wls;
    Visit(v, &o);
    v.Finish();
    CheckOptionsOrThrow(o);
    return use(std::unique_ptr<Matcher>(new OpenCvSgbmAdapter(o)));
  }
  std::string known;
  for (const auto& n : MatcherNames()) {
    if (!known.empty()) known += ", ";
    known += n;
  }
  throw InvalidConfiguration("unknown matcher '" + spec.name +
                             "' (known: " + known + ")");
}

}  // namespace

const std::vector<std::string>& MatcherNames() {
  static const std::vector<std::string> names = {"sgm",
                                                 "opencv-bm",
                                                 "opencv-sgbm",
                                                 "opencv-sgbm3way",
                                                 "opencv-hh",
                                                 "opencv-hh4",
                                                 "opencv-sgbm3way-tuned"};
  return names;
}

std::unique_ptr<Matcher> MakeMatcher(const MatcherSpec& spec) {
  return WithOptions(
      spec, nullptr, [](std::unique_ptr<Matcher> m) { return m; });
}

nlohmann::json MatcherSettings(const MatcherSpec& spec) {
  nlohmann::json out = nlohmann::json::object();
  WithOptions(spec, &out, [](std::unique_ptr<Matcher>) { return 0; });
  return out;
}

MatcherSpec MatcherSpecFromJson(const nlohmann::json& json,
                                const std::string& source) {
  if (!json.is_object()) {
    throw InvalidInput::InFile(source, "is not a JSON object");
  }
  MatcherSpec spec;
  for (const auto& item : json.items()) {
    const std::string& key = item.key();
    const nlohmann::json& value = item.value();
    auto need = [&](bool ok, const char* what) {
      if (!ok) {
        throw InvalidInput::InFile(
            source, "'" + key + "' must be " + what + ", got " + value.dump());
      }
    };
    if (key == "matcher") {
      need(value.is_string(), "a matcher name");
      spec.name = value.get<std::string>();
    } else if (key == "min_disparity") {
      need(value.is_number_integer(), "an integer");
      spec.range.min_disparity = value.get<int>();
    } else if (key == "num_disparities") {
      need(value.is_number_integer(), "an integer");
      spec.range.num_disparities = value.get<int>();
    } else if (key == "wls") {
      need(value.is_boolean(), "true or false");
      spec.wls = value.get<bool>();
    } else if (key == "settings") {
      need(value.is_object(), "a JSON object");
      spec.settings = value;
    } else {
      throw InvalidInput::InFile(
          source,
          "has an unknown key '" + key +
              "' (keys: matcher, min_disparity, num_disparities, wls, "
              "settings)");
    }
  }
  return spec;
}

nlohmann::json MatcherSpecToJson(const MatcherSpec& spec) {
  return {{"matcher", spec.name},
          {"min_disparity", spec.range.min_disparity},
          {"num_disparities", spec.range.num_disparities},
          {"wls", spec.wls},
          {"settings", spec.settings}};
}

MatcherSpec ReadMatcherConfig(const std::string& path) {
  return MatcherSpecFromJson(io::ReadJsonFile(path), path);
}

}  // namespace stereocell::stereo
