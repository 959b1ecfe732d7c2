#include "stereocell/rectify/epipolar_check.h"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace stereocell::rectify {
namespace {

cv::Mat Gray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
}

// Refines the right position of a match to a sub-pixel by normalised
// cross-correlation of a patch around the left point over a +-3 px window,
// with a parabola through the peak and its neighbours in x and y. ORB's
// keypoints sit on integer pixels at pyramid level 0, too coarse to judge a
// rectification. Returns false when the patch leaves an image or the peak
// is flat or on the window's edge.
bool RefineMatch(const cv::Mat& left,
                 const cv::Mat& right,
                 cv::Point2f a,
                 cv::Point2f* b) {
  constexpr int kHalf = 7, kSearch = 3;
  const cv::Point ia(cvRound(a.x), cvRound(a.y));
  const cv::Point ib(cvRound(b->x), cvRound(b->y));
  const cv::Rect patch(
      ia.x - kHalf, ia.y - kHalf, 2 * kHalf + 1, 2 * kHalf + 1);
  const cv::Rect window(ib.x - kHalf - kSearch,
                        ib.y - kHalf - kSearch,
                        2 * (kHalf + kSearch) + 1,
                        2 * (kHalf + kSearch) + 1);
  const cv::Rect inside_l(0, 0, left.cols, left.rows);
  const cv::Rect inside_r(0, 0, right.cols, right.rows);
  if ((patch & inside_l) != patch || (window & inside_r) != window) {
    return false;
  }
  cv::Mat score;
  cv::matchTemplate(right(window), left(patch), score, cv::TM_CCOEFF_NORMED);
  cv::Point peak;
  double best = 0;
  cv::minMaxLoc(score, nullptr, &best, nullptr, &peak);
  if (best < 0.8 || peak.x == 0 || peak.y == 0 || peak.x == score.cols - 1 ||
      peak.y == score.rows - 1) {
    return false;
  }
  auto vertex = [](float m, float c, float p) {
    const float den = m - 2 * c + p;
    return den < 0 ? 0.5f * (m - p) / den : 0.0f;
  };
  const float* row = score.ptr<float>(peak.y);
  const float dx = vertex(row[peak.x - 1], row[peak.x], row[peak.x + 1]);
  const float dy = vertex(score.at<float>(peak.y - 1, peak.x),
                          row[peak.x],
                          score.at<float>(peak.y + 1, peak.x));
  // The patch centre (integer ia) maps to this right position; carry a's
  // own fractional part across.
  b->x = static_cast<float>(window.x + kHalf + peak.x) + dx + (a.x - ia.x);
  b->y = static_cast<float>(window.y + kHalf + peak.y) + dy + (a.y - ia.y);
  return true;
}

}  // namespace

VerticalDisparity VerticalDisparityOf(const std::vector<cv::Point2f>& left,
                                      const std::vector<cv::Point2f>& right,
                                      const std::string& method) {
  VerticalDisparity out;
  out.method = left.empty() ? "none" : method;
  out.matches = static_cast<int>(left.size());
  if (left.empty()) return out;
  std::vector<double> dy;
  for (std::size_t i = 0; i < left.size(); ++i) {
    dy.push_back(std::abs(left[i].y - right[i].y));
  }
  double sum = 0;
  for (double d : dy) sum += d;
  out.mean_abs_px = sum / static_cast<double>(dy.size());
  out.max_abs_px = *std::max_element(dy.begin(), dy.end());
  std::nth_element(
      dy.begin(), dy.begin() + static_cast<long>(dy.size() / 2), dy.end());
  out.median_abs_px = dy[dy.size() / 2];
  return out;
}

VerticalDisparity MeasureVerticalDisparity(
    const cv::Mat& left_rect,
    const cv::Mat& right_rect,
    const std::optional<calib::BoardSpec>& board) {
  const cv::Mat left = Gray(left_rect), right = Gray(right_rect);
  if (board) {
    for (calib::Detector detector :
         {calib::Detector::kClassic, calib::Detector::kSectorBased}) {
      auto l = calib::DetectBoard(left, *board, detector);
      auto r = calib::DetectBoard(right, *board, detector);
      if (l && r) {
        if ((l->back() - l->front()).dot(r->back() - r->front()) < 0) {
          std::reverse(r->begin(), r->end());
        }
        return VerticalDisparityOf(*l, *r, "chessboard");
      }
    }
  }
  auto orb = cv::ORB::create(3000);
  std::vector<cv::KeyPoint> kl, kr;
  cv::Mat dl, dr;
  orb->detectAndCompute(left, cv::noArray(), kl, dl);
  orb->detectAndCompute(right, cv::noArray(), kr, dr);
  if (dl.empty() || dr.empty()) return VerticalDisparityOf({}, {}, "features");
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> forward;
  matcher.knnMatch(dl, dr, forward, 2);
  std::vector<cv::DMatch> backward;
  matcher.match(dr, dl, backward);
  std::vector<cv::Point2f> pl, pr;
  for (const auto& m : forward) {
    if (m.size() < 2 || m[0].distance > 0.75f * m[1].distance) continue;
    if (backward[static_cast<std::size_t>(m[0].trainIdx)].trainIdx !=
        m[0].queryIdx) {
      continue;
    }
    const cv::Point2f a = kl[static_cast<std::size_t>(m[0].queryIdx)].pt;
    cv::Point2f b = kr[static_cast<std::size_t>(m[0].trainIdx)].pt;
    if (!RefineMatch(left, right, a, &b)) continue;
    // A wrong match is usually far off the epipolar line; a rectified
    // pair's true matches are within a few pixels and have d >= 0.
    if (std::abs(a.y - b.y) >= 8 || a.x - b.x < -2) continue;
    pl.push_back(a);
    pr.push_back(b);
  }
  if (pl.empty()) return VerticalDisparityOf({}, {}, "features");
  // Drop the remaining wrong matches: |dy| far from the median dy, by more
  // than 4 robust sigmas (1.4826 MAD) or 1 px, whichever is larger.
  std::vector<double> dy;
  for (std::size_t i = 0; i < pl.size(); ++i) dy.push_back(pl[i].y - pr[i].y);
  auto median = [](std::vector<double> v) {
    std::nth_element(
        v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  const double m = median(dy);
  std::vector<double> deviation;
  deviation.reserve(dy.size());
  for (double d : dy) deviation.push_back(std::abs(d - m));
  const double limit = std::max(1.0, 4 * 1.4826 * median(deviation));
  std::vector<cv::Point2f> il, ir;
  for (std::size_t i = 0; i < pl.size(); ++i) {
    if (std::abs(dy[i] - m) <= limit) {
      il.push_back(pl[i]);
      ir.push_back(pr[i]);
    }
  }
  VerticalDisparity out = VerticalDisparityOf(il, ir, "features");
  out.rejected = static_cast<int>(pl.size() - il.size());
  return out;
}

}  // namespace stereocell::rectify
