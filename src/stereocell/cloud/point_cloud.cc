#include "stereocell/cloud/point_cloud.h"

#include "stereocell/core/error.h"
#include "stereocell/core/parallel.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace stereocell::cloud {

int OrganizedCloud::CountValid() const {
  int n = 0;
  for (int y = 0; y < points.rows; ++y) {
    for (int x = 0; x < points.cols; ++x) {
      n += std::isfinite(points.at<cv::Vec3f>(y, x)[2]);
    }
  }
  return n;
}

OrganizedCloud Reproject(const cv::Mat& disparity,
                         const cv::Matx44d& q,
                         const cv::Mat& left_colour,
                         double max_depth_mm) {
  STEREOCELL_CHECK(disparity.type() == CV_32FC1);
  STEREOCELL_CHECK(left_colour.empty() ||
                   left_colour.size() == disparity.size());
  OrganizedCloud cloud;
  cloud.points.create(disparity.size(), CV_32FC3);
  if (left_colour.empty()) {
    cloud.colours = cv::Mat(disparity.size(), CV_8UC3, cv::Scalar::all(200));
  } else if (left_colour.channels() == 1) {
    cv::cvtColor(left_colour, cloud.colours, cv::COLOR_GRAY2BGR);
  } else {
    cloud.colours = left_colour.clone();
  }
  const cv::Vec3f none(NAN, NAN, NAN);
  // Rows in bands on all cores.
  constexpr int kBand = 32;
  ParallelFor(static_cast<std::size_t>((disparity.rows + kBand - 1) / kBand),
              [&](std::size_t band) {
                const int y0 = static_cast<int>(band) * kBand;
                const int y1 = std::min(disparity.rows, y0 + kBand);
                for (int y = y0; y < y1; ++y) {
                  const float* drow = disparity.ptr<float>(y);
                  auto* prow = cloud.points.ptr<cv::Vec3f>(y);
                  for (int x = 0; x < disparity.cols; ++x) {
                    const float d = drow[x];
                    cv::Vec3f& p = prow[x];
                    p = none;
                    if (!std::isfinite(d) || d <= 0) continue;
                    const cv::Vec4d h = q * cv::Vec4d(x, y, d, 1.0);
                    if (!(h[3] > 0)) continue;
                    const double z = h[2] / h[3];
                    if (!(z > 0 && z <= max_depth_mm)) continue;
                    p = cv::Vec3f(static_cast<float>(h[0] / h[3]),
                                  static_cast<float>(h[1] / h[3]),
                                  static_cast<float>(z));
                  }
                }
              });
  return cloud;
}

PointSet Flatten(const OrganizedCloud& cloud, const cv::Mat& keep) {
  STEREOCELL_CHECK(cloud.points.type() == CV_32FC3 &&
                   cloud.colours.type() == CV_8UC3 &&
                   cloud.colours.size() == cloud.points.size());
  STEREOCELL_CHECK(keep.empty() || (keep.type() == CV_8UC1 &&
                                    keep.size() == cloud.points.size()));
  PointSet out;
  out.frame = cloud.frame;
  out.points.reserve(static_cast<std::size_t>(cloud.points.total()));
  out.colours.reserve(static_cast<std::size_t>(cloud.points.total()));
  for (int y = 0; y < cloud.points.rows; ++y) {
    const auto* p = cloud.points.ptr<cv::Vec3f>(y);
    const auto* c = cloud.colours.ptr<cv::Vec3b>(y);
    const uchar* k = keep.empty() ? nullptr : keep.ptr(y);
    for (int x = 0; x < cloud.points.cols; ++x) {
      if (!std::isfinite(p[x][0]) || !std::isfinite(p[x][1]) ||
          !std::isfinite(p[x][2]) || (k != nullptr && k[x] == 0)) {
        continue;
      }
      out.points.emplace_back(p[x][0], p[x][1], p[x][2]);
      out.colours.emplace_back(c[x][2], c[x][1], c[x][0]);  // BGR -> RGB
    }
  }
  return out;
}

}  // namespace stereocell::cloud
