#include "stereocell/core/stereo_rig.h"

#include <cmath>
#include <sstream>

namespace stereocell {
namespace {

bool AllFinite(const cv::Mat& m) { return cv::checkRange(m); }

template <int R, int C>
bool AllFinite(const cv::Matx<double, R, C>& m) {
  for (int i = 0; i < R * C; ++i) {
    if (!std::isfinite(m.val[i])) return false;
  }
  return true;
}

bool Fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

bool CheckCamera(const CameraModel& camera,
                 const char* name,
                 std::string* error) {
  const std::string field = std::string(name);
  if (!AllFinite(camera.camera_matrix)) {
    return Fail(error, field + " camera matrix has non-finite entries");
  }
  if (!(camera.fx() > 0 && camera.fy() > 0)) {
    std::ostringstream s;
    s << field << " focal length must be positive (fx = " << camera.fx()
      << ", fy = " << camera.fy() << ")";
    return Fail(error, s.str());
  }
  const cv::Matx33d& k = camera.camera_matrix;
  if (k(1, 0) != 0 || k(2, 0) != 0 || k(2, 1) != 0 || k(2, 2) != 1) {
    return Fail(error,
                field +
                    " camera matrix must have the form "
                    "[fx s cx; 0 fy cy; 0 0 1]");
  }
  const int n = static_cast<int>(camera.distortion.total());
  if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
    return Fail(error,
                field + " distortion has " + std::to_string(n) +
                    " coefficients (expected 0, 4, 5, 8, 12 or 14)");
  }
  if (n > 0 && !AllFinite(camera.distortion)) {
    return Fail(error, field + " distortion has non-finite entries");
  }
  return true;
}

}  // namespace

double Rectification::baseline_mm() const {
  const double f = projection_right(0, 0);
  return f != 0 ? std::abs(projection_right(0, 3) / f) : 0.0;
}

double Rectification::doffs_px() const {
  return projection_right(0, 2) - projection_left(0, 2);
}

bool StereoRig::Check(std::string* error) const {
  if (image_size.width < kMinImageSide || image_size.height < kMinImageSide ||
      image_size.width > kMaxImageSide || image_size.height > kMaxImageSide) {
    std::ostringstream s;
    s << "image size " << image_size.width << "x" << image_size.height
      << " is outside " << kMinImageSide << ".." << kMaxImageSide
      << " pixels a side";
    return Fail(error, s.str());
  }
  if (!CheckCamera(left, "left", error)) return false;
  if (!CheckCamera(right, "right", error)) return false;
  if (!AllFinite(right_from_left_rotation) ||
      !AllFinite(cv::Matx<double, 3, 1>(right_from_left_translation_mm.val))) {
    return Fail(error, "right_from_left has non-finite entries");
  }
  const cv::Matx33d should_be_identity =
      right_from_left_rotation.t() * right_from_left_rotation;
  if (cv::norm(should_be_identity - cv::Matx33d::eye()) > 1e-6 ||
      cv::determinant(right_from_left_rotation) < 0) {
    return Fail(error, "right_from_left rotation is not a rotation matrix");
  }
  if (!(baseline_mm() > 0)) {
    return Fail(error, "baseline is zero: the two cameras coincide");
  }
  if (has_rectification) {
    const Rectification& r = rectification;
    if (!AllFinite(r.rect_left_from_left) ||
        !AllFinite(r.rect_right_from_right) || !AllFinite(r.projection_left) ||
        !AllFinite(r.projection_right) || !AllFinite(r.disparity_to_depth)) {
      return Fail(error, "rectification has non-finite entries");
    }
    for (const cv::Matx33d* m :
         {&r.rect_left_from_left, &r.rect_right_from_right}) {
      if (cv::norm(m->t() * *m - cv::Matx33d::eye()) > 1e-6 ||
          cv::determinant(*m) < 0) {
        return Fail(error, "rectification R1/R2 is not a rotation matrix");
      }
    }
    if (!(r.f_px() > 0)) {
      return Fail(error, "rectified focal length P1(0,0) must be positive");
    }
  }
  return true;
}

}  // namespace stereocell
