// A random but plausible stereo rig over a table, for ground truth: two
// pinhole cameras with Brown-Conrady distortion, a small rotation between
// them, looking down at the table from about `stage_distance_mm`.
#pragma once

#include "stereocell/core/stereo_rig.h"

#include <cstdint>
#include <string>

namespace stereocell::synth {

struct SynthRigOptions {
  cv::Size image_size{1280, 960};
  double focal_px = 1050;          // nominal; each camera varies by ~1 %
  double baseline_mm = 0;          // 0 = random in [40, 120]
  double stage_distance_mm = 650;  // left optical centre above the table
  double max_tilt_deg = 1.0;       // of the rig from looking straight down
  // > 0: the rig tilted by exactly this much from looking straight down, in
  // a random direction (a table tilted towards the cameras), instead of up
  // to max_tilt_deg.
  double tilt_deg = 0;
  bool Check(std::string* error) const;
};

// The rig and where it hangs: table_from_left maps left-camera points to
// the table frame (X_table = R X_left + t).
struct SynthRig {
  StereoRig rig;  // no rectification
  cv::Matx33d table_from_left_rotation;
  cv::Vec3d table_from_left_translation_mm;

  cv::Matx33d table_from_right_rotation() const;
  cv::Vec3d table_from_right_translation_mm() const;
};

SynthRig RandomRig(const SynthRigOptions& options, uint32_t seed);

}  // namespace stereocell::synth
