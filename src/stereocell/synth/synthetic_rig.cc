#include "stereocell/synth/synthetic_rig.h"

#include "stereocell/core/options.h"

#include <opencv2/calib3d.hpp>

#include <random>

namespace stereocell::synth {

bool SynthRigOptions::Check(std::string* error) const {
  if (image_size.width < 64 || image_size.height < 48) {
    return ViolatedConstraint(error,
                              "SynthRigOptions",
                              "image_size.width",
                              image_size.width,
                              "image at least 64x48");
  }
  if (!(focal_px > 0)) {
    return ViolatedConstraint(
        error, "SynthRigOptions", "focal_px", focal_px, "focal_px > 0");
  }
  if (baseline_mm != 0 && !(baseline_mm >= 10 && baseline_mm <= 500)) {
    return ViolatedConstraint(error,
                              "SynthRigOptions",
                              "baseline_mm",
                              baseline_mm,
                              "baseline_mm == 0 (random) or in [10, 500]");
  }
  if (!(stage_distance_mm >= 200 && stage_distance_mm <= 3000)) {
    return ViolatedConstraint(error,
                              "SynthRigOptions",
                              "stage_distance_mm",
                              stage_distance_mm,
                              "stage_distance_mm in [200, 3000]");
  }
  if (!(max_tilt_deg >= 0 && max_tilt_deg <= 20)) {
    return ViolatedConstraint(error,
                              "SynthRigOptions",
                              "max_tilt_deg",
                              max_tilt_deg,
                              "max_tilt_deg in [0, 20]");
  }
  if (!(tilt_deg >= 0 && tilt_deg <= 30)) {
    return ViolatedConstraint(
        error, "SynthRigOptions", "tilt_deg", tilt_deg, "tilt_deg in [0, 30]");
  }
  return true;
}

cv::Matx33d SynthRig::table_from_right_rotation() const {
  return table_from_left_rotation * rig.right_from_left_rotation.t();
}

cv::Vec3d SynthRig::table_from_right_translation_mm() const {
  // Right centre in the left frame: -R^T t.
  const cv::Vec3d centre_in_left =
      -(rig.right_from_left_rotation.t() * rig.right_from_left_translation_mm);
  return table_from_left_rotation * centre_in_left +
         table_from_left_translation_mm;
}

SynthRig RandomRig(const SynthRigOptions& options, uint32_t seed) {
  CheckOptionsOrThrow(options);
  std::mt19937 rng(seed * 2654435761u + 17u);
  std::uniform_real_distribution<double> uni(-1, 1);
  SynthRig out;
  StereoRig& rig = out.rig;
  rig.source = "stereocell synth (true rig)";
  rig.image_size = options.image_size;
  const double w = options.image_size.width, h = options.image_size.height;
  const double scale = w / 1280.0;
  auto camera = [&](CameraModel* c) {
    const double f = options.focal_px * (1 + 0.01 * uni(rng));
    c->camera_matrix = {f * (1 + 0.002 * uni(rng)),
                        0,
                        (w - 1) / 2 + 12 * scale * uni(rng),
                        0,
                        f,
                        (h - 1) / 2 + 12 * scale * uni(rng),
                        0,
                        0,
                        1};
    c->distortion = (cv::Mat_<double>(1, 5) << -0.16 + 0.08 * uni(rng),
                     0.06 + 0.04 * uni(rng),
                     6e-4 * uni(rng),
                     6e-4 * uni(rng),
                     -0.01 + 0.01 * uni(rng));
  };
  camera(&rig.left);
  camera(&rig.right);
  const double baseline = options.baseline_mm > 0
                              ? options.baseline_mm
                              : 80 + 40 * uni(rng);  // [40, 120]
  cv::Rodrigues(cv::Vec3d(0.012 * uni(rng), 0.012 * uni(rng), 0.012 * uni(rng)),
                rig.right_from_left_rotation);
  // The right camera's centre sits at (+baseline, small, small) in the left
  // frame; t = -R c.
  const cv::Vec3d centre(
      baseline, 0.01 * baseline * uni(rng), 0.01 * baseline * uni(rng));
  rig.right_from_left_translation_mm = -(rig.right_from_left_rotation * centre);
  // Looking down: camera x = table x, camera y = -table y, z = -table z,
  // then a small tilt.
  const cv::Matx33d down(1, 0, 0, 0, -1, 0, 0, 0, -1);
  cv::Matx33d tilt;
  const double max_tilt = options.max_tilt_deg * M_PI / 180;
  if (options.tilt_deg > 0) {
    // Tilted by exactly tilt_deg about a horizontal axis of the table, then
    // turned a little about the table's normal.
    const double azimuth = M_PI * uni(rng);
    const double yaw = 0.05 * uni(rng);
    const double angle = options.tilt_deg * M_PI / 180;
    cv::Matx33d about_z;
    cv::Rodrigues(cv::Vec3d(0, 0, yaw), about_z);
    cv::Matx33d about_axis;
    cv::Rodrigues(
        cv::Vec3d(angle * std::cos(azimuth), angle * std::sin(azimuth), 0),
        about_axis);
    tilt = about_axis * about_z;
  } else {
    cv::Rodrigues(cv::Vec3d(max_tilt * uni(rng),
                            max_tilt * uni(rng),
                            0.5 * max_tilt * uni(rng)),
                  tilt);
  }
  out.table_from_left_rotation = tilt * down;
  out.table_from_left_translation_mm = {0, 0, options.stage_distance_mm};
  return out;
}

}  // namespace stereocell::synth
