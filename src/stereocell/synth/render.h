// Rendering a scene through one camera of a rig, and the ground truth that
// comes with it.
#pragma once

#include "stereocell/core/stereo_rig.h"
#include "stereocell/synth/scene.h"
#include "stereocell/synth/synthetic_rig.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace stereocell::synth {

// Unit rays in the camera frame through distorted pixel positions (the
// inverse of OpenCV's projectPoints for k1 k2 p1 p2 k3).
std::vector<cv::Vec3d> PixelRays(const CameraModel& camera,
                                 const std::vector<cv::Point2d>& pixels);

struct RenderOptions {
  int samples_per_axis = 2;  // supersampling: s x s rays a pixel
  double noise_sigma = 1.0;  // Gaussian sensor noise, 8-bit levels
  uint32_t noise_seed = 1;
  bool quiet = true;
  bool Check(std::string* error) const;
};

struct RenderedView {
  cv::Mat image;   // CV_8UC3 (BGR)
  cv::Mat depth;   // CV_32FC1: z in the camera frame (mm) of each pixel
                   // centre's ray; NaN where the ray hits nothing
  cv::Mat object;  // CV_16SC1: Hit::object of each pixel centre's ray
                   // (-32768 for nothing)
};

// Renders what `camera` (intrinsics and distortion) at table_from_camera
// sees. Rays are exact: each distorted sub-pixel position is undistorted
// (iteratively, to ~1e-9 px) into a ray. Only the first five distortion
// coefficients (k1 k2 p1 p2 k3) are used.
RenderedView RenderView(const Scene& scene,
                        const CameraModel& camera,
                        cv::Size image_size,
                        const cv::Matx33d& table_from_camera_rotation,
                        const cv::Vec3d& table_from_camera_translation_mm,
                        const RenderOptions& options);

struct StereoViews {
  RenderedView left, right;
};

// Both cameras of `rig` at their poses over the table; the left image gets
// sensor noise from `noise_seed`, the right from noise_seed + 1.
StereoViews RenderStereo(const Scene& scene,
                         const SynthRig& rig,
                         RenderOptions options,
                         uint32_t noise_seed);

struct RectifiedTruth {
  // CV_32FC1 disparity x_left - x_right in the left rectified image of
  // `rig` (its rectification), NaN where the ray hits nothing.
  cv::Mat disparity;
  // CV_8UC1: 255 seen by both cameras (and matched inside the right
  // image), 128 hidden from the right camera or matched outside it, 0 no
  // surface (Middlebury's mask0nocc encoding).
  cv::Mat visibility;
  // CV_32FC1: depth Z in the left rectified frame, mm.
  cv::Mat depth;
};

// Ground-truth disparity for `rig`'s rectification (the true rig's or one
// calibrated from its images); the rig's left camera frame is the true left
// camera of `truth`, whose right camera's true centre decides visibility.
RectifiedTruth RenderRectifiedTruth(const Scene& scene,
                                    const StereoRig& rig,
                                    const SynthRig& truth);

}  // namespace stereocell::synth
