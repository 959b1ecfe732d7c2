#include "stereocell/io/ros_camera_info.h"

#include <iomanip>
#include <sstream>

namespace stereocell::io {
namespace {

void WriteMatrix(std::ostringstream& s,
                 const char* name,
                 int rows,
                 int cols,
                 const double* data) {
  s << name << ":\n  rows: " << rows << "\n  cols: " << cols << "\n  data: [";
  for (int i = 0; i < rows * cols; ++i) {
    s << (i ? ", " : "") << data[i];
  }
  s << "]\n";
}

}  // namespace

std::string RosCameraInfoYaml(const StereoRig& rig, RigSide side) {
  const bool left = side == RigSide::kLeft;
  const CameraModel& camera = left ? rig.left : rig.right;
  cv::Matx33d rect = cv::Matx33d::eye();
  cv::Matx34d projection;
  if (rig.has_rectification) {
    rect = left ? rig.rectification.rect_left_from_left
                : rig.rectification.rect_right_from_right;
    projection = left ? rig.rectification.projection_left
                      : rig.rectification.projection_right;
  } else {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) projection(r, c) = camera.camera_matrix(r, c);
  }
  // ROS measures lengths in metres: P(0,3) = -fx' * B with B in metres.
  for (int r = 0; r < 3; ++r) projection(r, 3) /= 1000.0;
  cv::Mat d = camera.distortion.clone().reshape(1, 1);
  std::ostringstream s;
  s << std::setprecision(12);
  s << "image_width: " << rig.image_size.width << "\n";
  s << "image_height: " << rig.image_size.height << "\n";
  s << "camera_name: " << (left ? "left" : "right") << "\n";
  WriteMatrix(s, "camera_matrix", 3, 3, camera.camera_matrix.val);
  s << "distortion_model: "
    << (d.total() > 5 ? "rational_polynomial" : "plumb_bob") << "\n";
  WriteMatrix(s,
              "distortion_coefficients",
              1,
              static_cast<int>(d.total()),
              d.ptr<double>());
  WriteMatrix(s, "rectification_matrix", 3, 3, rect.val);
  WriteMatrix(s, "projection_matrix", 3, 4, projection.val);
  return s.str();
}

}  // namespace stereocell::io
