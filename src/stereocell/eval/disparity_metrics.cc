#include "stereocell/eval/disparity_metrics.h"

#include "stereocell/core/error.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace stereocell::eval {

DisparityScore ScoreDisparity(const cv::Mat& estimate,
                              const cv::Mat& truth,
                              const cv::Mat& mask,
                              double threshold_px) {
  STEREOCELL_CHECK(estimate.type() == CV_32FC1 && truth.type() == CV_32FC1 &&
                   estimate.size() == truth.size())
      << "estimate and truth must be CV_32FC1 of one size";
  STEREOCELL_CHECK(mask.empty() ||
                   (mask.type() == CV_8UC1 && mask.size() == truth.size()));
  long evaluated = 0, valid = 0, bad = 0, bad_valid = 0;
  double abs_sum = 0;
  for (int y = 0; y < truth.rows; ++y) {
    for (int x = 0; x < truth.cols; ++x) {
      const float gt = truth.at<float>(y, x);
      if (!std::isfinite(gt) || (!mask.empty() && mask.at<uchar>(y, x) == 0)) {
        continue;
      }
      ++evaluated;
      const float d = estimate.at<float>(y, x);
      if (!std::isfinite(d)) {
        ++bad;
        continue;
      }
      ++valid;
      const double e = std::abs(d - gt);
      abs_sum += e;
      if (e > threshold_px) {
        ++bad;
        ++bad_valid;
      }
    }
  }
  DisparityScore score;
  score.evaluated = static_cast<int>(evaluated);
  if (evaluated > 0) {
    score.bad_pct = 100.0 * bad / evaluated;
    score.coverage_pct = 100.0 * valid / evaluated;
  }
  if (valid > 0) {
    score.bad_valid_pct = 100.0 * bad_valid / valid;
    score.mean_abs_error_px = abs_sum / valid;
  }
  return score;
}

double MedianDepthErrorMm(const cv::Mat& estimate,
                          const cv::Mat& truth,
                          const cv::Mat& mask,
                          double focal_px,
                          double baseline_mm,
                          double doffs_px) {
  STEREOCELL_CHECK(estimate.type() == CV_32FC1 && truth.type() == CV_32FC1 &&
                   estimate.size() == truth.size());
  STEREOCELL_CHECK(mask.empty() || mask.size() == truth.size());
  const double fb = focal_px * baseline_mm;
  std::vector<double> errors;
  for (int y = 0; y < truth.rows; ++y) {
    const float* e = estimate.ptr<float>(y);
    const float* t = truth.ptr<float>(y);
    const uchar* m = mask.empty() ? nullptr : mask.ptr(y);
    for (int x = 0; x < truth.cols; ++x) {
      if ((m != nullptr && m[x] == 0) || !std::isfinite(e[x]) ||
          !std::isfinite(t[x]) || e[x] + doffs_px <= 0 ||
          t[x] + doffs_px <= 0) {
        continue;
      }
      errors.push_back(
          std::abs(fb / (e[x] + doffs_px) - fb / (t[x] + doffs_px)));
    }
  }
  if (errors.empty()) return NAN;
  auto mid = errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2);
  std::nth_element(errors.begin(), mid, errors.end());
  return *mid;
}

}  // namespace stereocell::eval
