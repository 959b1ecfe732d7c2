// The stereo rig: two pinhole cameras with Brown-Conrady distortion, the
// pose of the right camera in the left camera's frame, and (optionally) the
// rectification that makes epipolar lines horizontal.
//
// Conventions
// - Image: x right, y down, origin at the centre of the top-left pixel.
// - Camera frame: z forward (optical axis), x right, y down; millimetres.
// - right_from_left maps a point in the left camera frame to the right one:
//   X_right = R * X_left + t. For a rig whose right camera really is on the
//   right, t.x is negative (about -baseline).
// - Distortion: OpenCV order (k1, k2, p1, p2, k3[, k4, k5, k6, ...]).
// - Rectification (OpenCV stereoRectify, CALIB_ZERO_DISPARITY): rect_left_
//   from_left = R1, rect_right_from_right = R2, P1/P2 project rectified
//   points, Q maps (x, y, d, 1) in the left rectified image to homogeneous
//   3D points in the left rectified frame:
//     Q = [1 0 0 -cx; 0 1 0 -cy; 0 0 0 f; 0 0 -1/Tx (cx - cx')/Tx],
//   Tx = P2(0,3) / f = -baseline; then Z = f * B / (d + doffs), doffs =
//   cx' - cx (0 after our own rectification).
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace stereocell {

struct CameraModel {
  // Intrinsic matrix [fx 0 cx; 0 fy cy; 0 0 1], pixels.
  cv::Matx33d camera_matrix = cv::Matx33d::eye();
  // Distortion coefficients, OpenCV order; 1xN double, N in {0,4,5,8,12,14}.
  cv::Mat distortion = cv::Mat::zeros(1, 5, CV_64F);

  double fx() const { return camera_matrix(0, 0); }
  double fy() const { return camera_matrix(1, 1); }
  double cx() const { return camera_matrix(0, 2); }
  double cy() const { return camera_matrix(1, 2); }
};

struct Rectification {
  cv::Matx33d rect_left_from_left = cv::Matx33d::eye();    // R1
  cv::Matx33d rect_right_from_right = cv::Matx33d::eye();  // R2
  cv::Matx34d projection_left;                             // P1
  cv::Matx34d projection_right;                            // P2
  cv::Matx44d disparity_to_depth;                          // Q
  // Rectangles of all-valid pixels in the rectified images.
  cv::Rect valid_roi_left;
  cv::Rect valid_roi_right;

  // Focal length and principal point of the rectified pair, pixels.
  double f_px() const { return projection_left(0, 0); }
  // Baseline of the rectified pair, millimetres (positive).
  double baseline_mm() const;
  // cx(right) - cx(left) of the rectified pair, pixels.
  double doffs_px() const;
};

// Image sides stereocell accepts, pixels (larger images are refused rather
// than allocated).
inline constexpr int kMinImageSide = 32;
inline constexpr int kMaxImageSide = 16384;

struct StereoRig {
  cv::Size image_size;  // pixels, both cameras
  CameraModel left;
  CameraModel right;
  cv::Matx33d right_from_left_rotation = cv::Matx33d::eye();
  cv::Vec3d right_from_left_translation_mm;
  // Present when has_rectification.
  bool has_rectification = false;
  Rectification rectification;
  // Where the rig came from ("stereocell calibrate", "middlebury calib.txt").
  std::string source;

  // Distance between the optical centres, millimetres.
  double baseline_mm() const {
    return cv::norm(right_from_left_translation_mm);
  }

  // Checks sizes, finiteness and plausibility; names the field at fault.
  bool Check(std::string* error) const;
};

}  // namespace stereocell
