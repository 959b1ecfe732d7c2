#include "stereocell/rectify/rectification.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace stereocell::rectify {

bool RectifyOptions::Check(std::string* error) const {
  if (!(alpha == -1.0 || (alpha >= 0.0 && alpha <= 1.0))) {
    return ViolatedConstraint(error,
                              "RectifyOptions",
                              "alpha",
                              alpha,
                              "alpha == -1 or 0 <= alpha <= 1");
  }
  return true;
}

StereoRig WithRectification(const RectifyOptions& options,
                            const StereoRig& rig) {
  CheckOptionsOrThrow(options);
  std::string error;
  STEREOCELL_CHECK(rig.Check(&error)) << error;
  StereoRig out = rig;
  cv::Mat r1, r2, p1, p2, q;
  cv::Rect roi1, roi2;
  cv::stereoRectify(rig.left.camera_matrix,
                    rig.left.distortion,
                    rig.right.camera_matrix,
                    rig.right.distortion,
                    rig.image_size,
                    rig.right_from_left_rotation,
                    rig.right_from_left_translation_mm,
                    r1,
                    r2,
                    p1,
                    p2,
                    q,
                    cv::CALIB_ZERO_DISPARITY,
                    options.alpha,
                    rig.image_size,
                    &roi1,
                    &roi2);
  Rectification& r = out.rectification;
  r.rect_left_from_left = cv::Matx33d(r1);
  r.rect_right_from_right = cv::Matx33d(r2);
  r.projection_left = cv::Matx34d(p1);
  r.projection_right = cv::Matx34d(p2);
  r.disparity_to_depth = cv::Matx44d(q);
  r.valid_roi_left = roi1;
  r.valid_roi_right = roi2;
  out.has_rectification = true;
  return out;
}

RectifyMaps BuildRectifyMaps(const StereoRig& rig) {
  STEREOCELL_CHECK(rig.has_rectification)
      << "the rig has no rectification; compute it first";
  RectifyMaps maps;
  maps.image_size = rig.image_size;
  const Rectification& r = rig.rectification;
  cv::initUndistortRectifyMap(rig.left.camera_matrix,
                              rig.left.distortion,
                              r.rect_left_from_left,
                              r.projection_left,
                              rig.image_size,
                              CV_32FC1,
                              maps.left_x,
                              maps.left_y);
  cv::initUndistortRectifyMap(rig.right.camera_matrix,
                              rig.right.distortion,
                              r.rect_right_from_right,
                              r.projection_right,
                              rig.image_size,
                              CV_32FC1,
                              maps.right_x,
                              maps.right_y);
  return maps;
}

namespace {

std::string SizeText(cv::Size size) {
  return std::to_string(size.width) + "x" + std::to_string(size.height);
}

}  // namespace

void CheckPairSize(cv::Size rig_size,
                   const cv::Mat& left,
                   const cv::Mat& right,
                   const std::string& left_name,
                   const std::string& right_name) {
  if (left.size() != right.size()) {
    throw InvalidInput("'" + left_name + "' is " + SizeText(left.size()) +
                       " but '" + right_name + "' is " +
                       SizeText(right.size()) +
                       ": a stereo pair must have one size");
  }
  if (left.size() != rig_size) {
    throw InvalidInput("'" + left_name + "' is " + SizeText(left.size()) +
                       " but the rig was calibrated at " + SizeText(rig_size) +
                       ": use images from the calibrated cameras at the "
                       "same resolution");
  }
}

RectifiedPair RectifyPair(const RectifyMaps& maps,
                          const cv::Mat& left,
                          const cv::Mat& right,
                          const std::string& left_name,
                          const std::string& right_name) {
  CheckPairSize(maps.image_size, left, right, left_name, right_name);
  RectifiedPair out;
  cv::remap(left,
            out.left,
            maps.left_x,
            maps.left_y,
            cv::INTER_LINEAR,
            cv::BORDER_CONSTANT);
  cv::remap(right,
            out.right,
            maps.right_x,
            maps.right_y,
            cv::INTER_LINEAR,
            cv::BORDER_CONSTANT);
  return out;
}

std::vector<cv::Point2f> RectifyPoints(const StereoRig& rig,
                                       Side side,
                                       const std::vector<cv::Point2f>& points) {
  STEREOCELL_CHECK(rig.has_rectification);
  const bool left = side == Side::kLeft;
  const CameraModel& camera = left ? rig.left : rig.right;
  const Rectification& r = rig.rectification;
  std::vector<cv::Point2f> out;
  if (points.empty()) return out;
  cv::undistortPoints(points,
                      out,
                      camera.camera_matrix,
                      camera.distortion,
                      left ? r.rect_left_from_left : r.rect_right_from_right,
                      left ? r.projection_left : r.projection_right);
  return out;
}

}  // namespace stereocell::rectify
