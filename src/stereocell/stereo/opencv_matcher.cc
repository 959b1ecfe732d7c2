#include "stereocell/stereo/opencv_matcher.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/disparity_filter.hpp>

#include <cmath>

namespace stereocell::stereo {
namespace {

// The settings both OpenCV matchers share: a range OpenCV accepts, the
// prefilter cap, the uniqueness ratio and the WLS filter's parameters.
bool CheckShared(const char* owner,
                 const DisparityRange& range,
                 int pre_filter_cap,
                 int uniqueness_ratio,
                 const OpenCvWlsOptions& wls,
                 std::string* error) {
  if (range.num_disparities < 16 || range.num_disparities % 16 != 0) {
    return ViolatedConstraint(error,
                              owner,
                              "range.num_disparities",
                              range.num_disparities,
                              "num_disparities % 16 == 0 and >= 16");
  }
  if (pre_filter_cap < 1 || pre_filter_cap > 63) {
    return ViolatedConstraint(error,
                              owner,
                              "pre_filter_cap",
                              pre_filter_cap,
                              "1 <= pre_filter_cap <= 63");
  }
  if (uniqueness_ratio < 0 || uniqueness_ratio > 100) {
    return ViolatedConstraint(error,
                              owner,
                              "uniqueness_ratio",
                              uniqueness_ratio,
                              "0 <= uniqueness_ratio <= 100");
  }
  if (!(wls.lambda > 0)) {
    return ViolatedConstraint(error, owner, "wls.lambda", wls.lambda, "> 0");
  }
  if (!(wls.sigma > 0)) {
    return ViolatedConstraint(error, owner, "wls.sigma", wls.sigma, "> 0");
  }
  return true;
}

}  // namespace

bool OpenCvSgbmOptions::Check(std::string* error) const {
  if (block_size < 1 || block_size > 11 || block_size % 2 == 0) {
    return ViolatedConstraint(error,
                              "OpenCvSgbmOptions",
                              "block_size",
                              block_size,
                              "odd and in [1, 11]");
  }
  if (p1 < 0 || p2 < 0 || (p2 != 0 && p2 <= p1)) {
    return ViolatedConstraint(error,
                              "OpenCvSgbmOptions",
                              "p2",
                              p2,
                              "p1, p2 >= 0 and p2 > p1 (0 = default)");
  }
  return CheckShared(
      "OpenCvSgbmOptions", range, pre_filter_cap, uniqueness_ratio, wls, error);
}

bool OpenCvBmOptions::Check(std::string* error) const {
  if (block_size < 5 || block_size > 255 || block_size % 2 == 0) {
    return ViolatedConstraint(error,
                              "OpenCvBmOptions",
                              "block_size",
                              block_size,
                              "odd and in [5, 255]");
  }
  if (texture_threshold < 0) {
    return ViolatedConstraint(error,
                              "OpenCvBmOptions",
                              "texture_threshold",
                              texture_threshold,
                              "texture_threshold >= 0");
  }
  return CheckShared(
      "OpenCvBmOptions", range, pre_filter_cap, uniqueness_ratio, wls, error);
}

namespace {

// Runs `matcher` on the (padded) pair, with the WLS filter if asked (its
// edge guide is `guide`, the left image as given: colour guides measured
// 13.1 % against 21.2 % for grey on eval3 with the tuned preset), and
// converts OpenCV's 16-bit fixed point (4 fractional bits, min - 1 =
// invalid) to the float/NaN contract on the original columns.
cv::Mat RunOpenCvMatcher(const cv::Ptr<cv::StereoMatcher>& matcher,
                         const OpenCvWlsOptions& wls,
                         const DisparityRange& range,
                         int pad,
                         const cv::Mat& left,
                         const cv::Mat& right,
                         const cv::Mat& guide,
                         cv::Mat* confidence) {
  cv::Mat l = left, r = right, g = guide;
  if (pad > 0) {
    cv::copyMakeBorder(left, l, 0, 0, pad, 0, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(right, r, 0, 0, pad, 0, cv::BORDER_REPLICATE);
    if (wls.enabled) {
      cv::copyMakeBorder(guide, g, 0, 0, pad, 0, cv::BORDER_REPLICATE);
    }
  }
  cv::Mat fixed;
  matcher->compute(l, r, fixed);  // CV_16S, 4 fractional bits
  const short invalid = static_cast<short>((range.min_disparity - 1) * 16);
  if (wls.enabled) {
    cv::Ptr<cv::ximgproc::DisparityWLSFilter> filter =
        cv::ximgproc::createDisparityWLSFilter(matcher);
    cv::Ptr<cv::StereoMatcher> right_matcher =
        cv::ximgproc::createRightMatcher(matcher);
    cv::Mat fixed_right, filtered;
    right_matcher->compute(r, l, fixed_right);
    filter->setLambda(wls.lambda);
    filter->setSigmaColor(wls.sigma);
    filter->filter(fixed, g, filtered, fixed_right);
    fixed = filtered;
    if (confidence != nullptr) {
      filter->getConfidenceMap()(cv::Rect(pad, 0, left.cols, left.rows))
          .convertTo(*confidence, CV_8U);
    }
  }
  fixed = fixed(cv::Rect(pad, 0, left.cols, left.rows));
  cv::Mat out(left.size(), CV_32F);
  for (int y = 0; y < out.rows; ++y) {
    const short* f = fixed.ptr<short>(y);
    float* o = out.ptr<float>(y);
    for (int x = 0; x < out.cols; ++x) {
      o[x] = f[x] <= invalid ? NAN : f[x] / 16.0f;
    }
  }
  if (confidence != nullptr) {
    const cv::Mat valid = out == out;  // 255 where not NaN
    if (wls.enabled) {
      cv::Mat c = *confidence;
      c.setTo(0, ~valid);
    } else {
      *confidence = valid;
    }
  }
  return out;
}

}  // namespace

bool IsOpenCvSgbmPreset(const std::string& name) {
  return name == "opencv-sgbm3way" || name == "opencv-sgbm" ||
         name == "opencv-hh" || name == "opencv-hh4" ||
         name == "opencv-sgbm3way-tuned";
}

OpenCvSgbmOptions OpenCvPreset(const std::string& name, DisparityRange range) {
  OpenCvSgbmOptions o;
  o.range = range;
  if (name == "opencv-sgbm3way" || name == "opencv-sgbm" ||
      name == "opencv-hh" || name == "opencv-hh4") {
    o.block_size = 3;
    o.pad_left = false;
    o.mode = name == "opencv-sgbm3way" ? OpenCvSgbmMode::kSgbm3Way
             : name == "opencv-sgbm"   ? OpenCvSgbmMode::kSgbm
             : name == "opencv-hh"     ? OpenCvSgbmMode::kHH
                                       : OpenCvSgbmMode::kHH4;
  } else if (name == "opencv-sgbm3way-tuned") {
    o.gray = true;
    o.block_size = 5;
    o.p1 = 2 * 25;
    o.p2 = 32 * 25;
    o.uniqueness_ratio = 0;
    o.disp12_max_diff = -1;
    o.speckle_window = 0;
    o.pre_filter_cap = 23;
    o.pad_left = true;
    // WLS, when asked: measured on eval3 with a colour guide, lambda 4000
    // and sigma 0.6 give 10.17 % (OpenCV's sample 8000 / 1.5: 13.11 %).
    o.wls.lambda = 4000;
    o.wls.sigma = 0.6;
  } else {
    throw InvalidConfiguration("unknown matcher '" + name +
                               "' (known: opencv-sgbm3way, opencv-sgbm, "
                               "opencv-hh, opencv-hh4, "
                               "opencv-sgbm3way-tuned)");
  }
  return o;
}

cv::Mat ComputeOpenCvSgbm(const OpenCvSgbmOptions& options,
                          const cv::Mat& left,
                          const cv::Mat& right,
                          cv::Mat* confidence) {
  CheckOptionsOrThrow(options);
  CheckStereoInput(left, right, options.range);
  cv::Mat l = left, r = right;
  if (options.gray && l.channels() == 3) {
    cv::cvtColor(left, l, cv::COLOR_BGR2GRAY);
    cv::cvtColor(right, r, cv::COLOR_BGR2GRAY);
  }
  const int pad = options.pad_left ? options.range.num_disparities : 0;
  const int cn = l.channels(), b = options.block_size;
  const int mode =
      options.mode == OpenCvSgbmMode::kSgbm3Way ? cv::StereoSGBM::MODE_SGBM_3WAY
      : options.mode == OpenCvSgbmMode::kSgbm   ? cv::StereoSGBM::MODE_SGBM
      : options.mode == OpenCvSgbmMode::kHH     ? cv::StereoSGBM::MODE_HH
                                                : cv::StereoSGBM::MODE_HH4;
  const auto sgbm =
      cv::StereoSGBM::create(options.range.min_disparity,
                             options.range.num_disparities,
                             b,
                             options.p1 > 0 ? options.p1 : 8 * cn * b * b,
                             options.p2 > 0 ? options.p2 : 32 * cn * b * b,
                             options.disp12_max_diff,
                             options.pre_filter_cap,
                             options.uniqueness_ratio,
                             options.speckle_window,
                             options.speckle_range,
                             mode);
  return RunOpenCvMatcher(
      sgbm, options.wls, options.range, pad, l, r, left, confidence);
}

cv::Mat ComputeOpenCvBm(const OpenCvBmOptions& options,
                        const cv::Mat& left,
                        const cv::Mat& right,
                        cv::Mat* confidence) {
  CheckOptionsOrThrow(options);
  CheckStereoInput(left, right, options.range);
  cv::Mat l = left, r = right;
  if (l.channels() == 3) {
    cv::cvtColor(left, l, cv::COLOR_BGR2GRAY);
    cv::cvtColor(right, r, cv::COLOR_BGR2GRAY);
  }
  const auto bm =
      cv::StereoBM::create(options.range.num_disparities, options.block_size);
  bm->setMinDisparity(options.range.min_disparity);
  bm->setPreFilterCap(options.pre_filter_cap);
  bm->setTextureThreshold(options.texture_threshold);
  bm->setUniquenessRatio(options.uniqueness_ratio);
  bm->setSpeckleWindowSize(options.speckle_window);
  bm->setSpeckleRange(options.speckle_range);
  bm->setDisp12MaxDiff(options.disp12_max_diff);
  const int pad = options.pad_left ? options.range.num_disparities : 0;
  return RunOpenCvMatcher(
      bm, options.wls, options.range, pad, l, r, left, confidence);
}

}  // namespace stereocell::stereo
