#include "stereocell/io/ply.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"

#include <cmath>
#include <cstring>

namespace stereocell::io {

int WritePlyPoints(const std::string& path,
                   const cv::Mat& points,
                   const cv::Mat& colours_bgr) {
  STEREOCELL_CHECK(points.type() == CV_32FC3 && colours_bgr.type() == CV_8UC3 &&
                   points.size() == colours_bgr.size());
  std::string body;
  int count = 0;
  for (int y = 0; y < points.rows; ++y) {
    for (int x = 0; x < points.cols; ++x) {
      const cv::Vec3f p = points.at<cv::Vec3f>(y, x);
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) ||
          !std::isfinite(p[2])) {
        continue;
      }
      const cv::Vec3b c = colours_bgr.at<cv::Vec3b>(y, x);
      char record[15];
      std::memcpy(record, &p[0], 12);  // x86-64 is little-endian
      record[12] = static_cast<char>(c[2]);
      record[13] = static_cast<char>(c[1]);
      record[14] = static_cast<char>(c[0]);
      body.append(record, 15);
      ++count;
    }
  }
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment stereocell, mm\n"
      "element vertex " +
      std::to_string(count) +
      "\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "end_header\n";
  WriteFileAtomically(path, header + body);
  return count;
}

}  // namespace stereocell::io
