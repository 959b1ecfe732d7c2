#include "stereocell/rectify/epipolar_check.h"

#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace stereocell::rectify {
namespace {

cv::Mat Gray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  return gray;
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
  std::nth_element(dy.begin(), dy.begin() + static_cast<long>(dy.size() / 2),
                   dy.end());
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
    const cv::Point2f b = kr[static_cast<std::size_t>(m[0].trainIdx)].pt;
    // A wrong match is usually far off the epipolar line; a rectified
    // pair's true matches are within a few pixels and have d >= 0.
    if (std::abs(a.y - b.y) >= 8 || a.x - b.x < -2) continue;
    pl.push_back(a);
    pr.push_back(b);
  }
  return VerticalDisparityOf(pl, pr, "features");
}

}  // namespace stereocell::rectify
