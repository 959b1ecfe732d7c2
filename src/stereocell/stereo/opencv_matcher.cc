#include "stereocell/stereo/opencv_matcher.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace stereocell::stereo {

bool OpenCvSgbmOptions::Check(std::string* error) const {
  if (block_size < 1 || block_size > 11 || block_size % 2 == 0) {
    return ViolatedConstraint(error,
                              "OpenCvSgbmOptions",
                              "block_size",
                              block_size,
                              "odd and in [1, 11]");
  }
  if (range.num_disparities < 16 || range.num_disparities % 16 != 0) {
    return ViolatedConstraint(error,
                              "OpenCvSgbmOptions",
                              "range.num_disparities",
                              range.num_disparities,
                              "num_disparities % 16 == 0 and >= 16");
  }
  if (p1 < 0 || p2 < 0 || (p2 != 0 && p2 <= p1)) {
    return ViolatedConstraint(error,
                              "OpenCvSgbmOptions",
                              "p2",
                              p2,
                              "p1, p2 >= 0 and p2 > p1 (0 = default)");
  }
  if (uniqueness_ratio < 0 || uniqueness_ratio > 100) {
    return ViolatedConstraint(error,
                              "OpenCvSgbmOptions",
                              "uniqueness_ratio",
                              uniqueness_ratio,
                              "0 <= uniqueness_ratio <= 100");
  }
  if (pre_filter_cap < 1 || pre_filter_cap > 63) {
    return ViolatedConstraint(error,
                              "OpenCvSgbmOptions",
                              "pre_filter_cap",
                              pre_filter_cap,
                              "1 <= pre_filter_cap <= 63");
  }
  return true;
}

OpenCvSgbmOptions OpenCvPreset(const std::string& name, DisparityRange range) {
  OpenCvSgbmOptions o;
  o.range = range;
  if (name == "opencv-sgbm3way" || name == "opencv-sgbm") {
    o.block_size = 3;
    o.pad_left = false;
    o.three_way = name == "opencv-sgbm3way";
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
  } else {
    throw InvalidConfiguration("unknown matcher '" + name +
                               "' (known: opencv-sgbm3way, opencv-sgbm, "
                               "opencv-sgbm3way-tuned)");
  }
  return o;
}

cv::Mat ComputeOpenCvSgbm(const OpenCvSgbmOptions& options,
                          const cv::Mat& left,
                          const cv::Mat& right) {
  CheckOptionsOrThrow(options);
  CheckStereoInput(left, right, options.range);
  cv::Mat l = left, r = right;
  if (options.gray && l.channels() == 3) {
    cv::cvtColor(left, l, cv::COLOR_BGR2GRAY);
    cv::cvtColor(right, r, cv::COLOR_BGR2GRAY);
  }
  const int pad = options.pad_left ? options.range.num_disparities : 0;
  if (pad > 0) {
    cv::copyMakeBorder(l, l, 0, 0, pad, 0, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(r, r, 0, 0, pad, 0, cv::BORDER_REPLICATE);
  }
  const int cn = l.channels(), b = options.block_size;
  auto sgbm =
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
                             options.three_way ? cv::StereoSGBM::MODE_SGBM_3WAY
                                               : cv::StereoSGBM::MODE_SGBM);
  cv::Mat fixed;
  sgbm->compute(l, r, fixed);  // CV_16S, 4 fractional bits
  fixed = fixed(cv::Rect(pad, 0, left.cols, left.rows));
  const short invalid =
      static_cast<short>((options.range.min_disparity - 1) * 16);
  cv::Mat out(left.size(), CV_32F);
  for (int y = 0; y < out.rows; ++y) {
    for (int x = 0; x < out.cols; ++x) {
      const short v = fixed.at<short>(y, x);
      out.at<float>(y, x) = v <= invalid ? NAN : v / 16.0f;
    }
  }
  return out;
}

}  // namespace stereocell::stereo
