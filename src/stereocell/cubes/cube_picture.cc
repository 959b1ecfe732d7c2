#include "stereocell/cubes/cube_picture.h"

#include "stereocell/cubes/cube_mesh.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <numeric>

namespace stereocell::cubes {

cv::Mat DrawCubes(const CubeModel& model,
                  int width,
                  const std::vector<cv::Vec3b>& colours) {
  const double c30 = std::cos(CV_PI / 6), s30 = 0.5;
  auto project = [&](double i, double j, double k) {
    return cv::Point2d((i - j) * c30, (i + j) * s30 - k);
  };
  if (model.cubes.empty())
    return cv::Mat(width / 2, width, CV_8UC3, {255, 255, 255});
  cv::Point2d lo(1e18, 1e18), hi(-1e18, -1e18);
  for (const auto& c : model.cubes) {
    for (int corner = 0; corner < 8; ++corner) {
      const cv::Point2d p = project(c[0] + (corner & 1),
                                    c[1] + ((corner >> 1) & 1),
                                    c[2] + (corner >> 2));
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
    }
  }
  const int margin = 20;
  const double scale = (width - 2 * margin) / std::max(1e-9, hi.x - lo.x);
  const int height = std::max(
      64, static_cast<int>(std::ceil((hi.y - lo.y) * scale)) + 2 * margin);
  cv::Mat picture(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double i, double j, double k) {
    const cv::Point2d p = project(i, j, k);
    return cv::Point(
        static_cast<int>(std::lround((p.x - lo.x) * scale)) + margin,
        static_cast<int>(std::lround((p.y - lo.y) * scale)) + margin);
  };
  std::vector<std::size_t> order(model.cubes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(
      order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        const auto& p = model.cubes[a];
        const auto& q = model.cubes[b];
        return p[0] + p[1] + p[2] < q[0] + q[1] + q[2];
      });
  const int levels = std::max(1, model.dims[2]);
  const bool edges = scale >= 4;
  for (std::size_t n : order) {
    const auto& c = model.cubes[n];
    const cv::Vec3b rgb =
        n < colours.size() ? colours[n] : LevelColour(c[2], levels);
    auto shade = [&](double f) {
      return cv::Scalar(rgb[2] * f, rgb[1] * f, rgb[0] * f);
    };
    const double i = c[0], j = c[1], k = c[2];
    const std::vector<std::vector<cv::Point>> faces = {{px(i, j, k + 1),
                                                        px(i + 1, j, k + 1),
                                                        px(i + 1, j + 1, k + 1),
                                                        px(i, j + 1, k + 1)},
                                                       {px(i + 1, j, k),
                                                        px(i + 1, j + 1, k),
                                                        px(i + 1, j + 1, k + 1),
                                                        px(i + 1, j, k + 1)},
                                                       {px(i, j + 1, k),
                                                        px(i + 1, j + 1, k),
                                                        px(i + 1, j + 1, k + 1),
                                                        px(i, j + 1, k + 1)}};
    const double light[3] = {1.0, 0.78, 0.6};
    for (int f = 0; f < 3; ++f) {
      cv::fillConvexPoly(picture, faces[f], shade(light[f]), cv::LINE_AA);
      if (edges) {
        cv::polylines(
            picture, faces[f], true, cv::Scalar(40, 40, 40), 1, cv::LINE_AA);
      }
    }
  }
  return picture;
}

}  // namespace stereocell::cubes
