#include "stereocell/calib/calib_report.h"

#include <cstdio>

namespace stereocell::calib {
namespace {

nlohmann::json CoverageJson(const Coverage& c) {
  return {{"x", c.x},
          {"y", c.y},
          {"size", c.size},
          {"skew", c.skew},
          {"cells", c.cells}};
}

nlohmann::json MatrixJson(const double* values, int rows, int cols) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < rows; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < cols; ++c) row.push_back(values[r * cols + c]);
    m.push_back(row);
  }
  return m;
}

}  // namespace

nlohmann::json CalibSummaryToJson(const CalibSummary& s, const StereoRig& rig) {
  nlohmann::json j;
  j["usable"] = s.usable;
  j["message"] = s.message;
  j["detector"] = s.detector;
  j["detector_reason"] = s.detector_reason;
  j["rms_px"] = s.rms_px;
  j["left_rms_px"] = s.left_rms_px;
  j["right_rms_px"] = s.right_rms_px;
  j["epipolar_px"] = s.epipolar_px;
  j["baseline_mm"] = s.baseline_mm;
  j["baseline_std_mm"] = s.baseline_std_mm;
  j["focal_px"] = s.focal_px;
  j["focal_std_px"] = s.focal_std_px;
  j["pairs_total"] = s.pairs_total;
  j["pairs_used"] = s.pairs_used;
  j["pairs_rejected"] = nlohmann::json::array();
  j["per_view"] = nlohmann::json::array();
  for (const auto& v : s.views) {
    if (!v.used) {
      j["pairs_rejected"].push_back({{"left", v.left_name},
                                     {"right", v.right_name},
                                     {"reason", v.reject_reason}});
    }
    j["per_view"].push_back({{"left", v.left_name},
                             {"right", v.right_name},
                             {"detector", v.detector},
                             {"used", v.used},
                             {"points", v.points},
                             {"left_rms_px", v.left_rms_px},
                             {"right_rms_px", v.right_rms_px},
                             {"stereo_rms_px", v.stereo_rms_px}});
  }
  j["coverage"] = {{"left", CoverageJson(s.left_coverage)},
                   {"right", CoverageJson(s.right_coverage)}};
  j["warnings"] = s.warnings;
  if (s.pairs_used > 0 && rig.image_size.width > 0) {
    j["rig"] = {
        {"image_size", {rig.image_size.width, rig.image_size.height}},
        {"left_camera_matrix", MatrixJson(rig.left.camera_matrix.val, 3, 3)},
        {"right_camera_matrix", MatrixJson(rig.right.camera_matrix.val, 3, 3)},
        {"right_from_left_rotation",
         MatrixJson(rig.right_from_left_rotation.val, 3, 3)},
        {"right_from_left_translation_mm",
         {rig.right_from_left_translation_mm[0],
          rig.right_from_left_translation_mm[1],
          rig.right_from_left_translation_mm[2]}}};
  }
  return j;
}

std::string CalibSummaryText(const CalibSummary& s) {
  std::string out;
  char line[512];
  std::snprintf(line,
                sizeof(line),
                "pairs used %d of %d, detector %s (%s)\n",
                s.pairs_used,
                s.pairs_total,
                s.detector.c_str(),
                s.detector_reason.c_str());
  out += line;
  if (s.pairs_used > 0) {
    std::snprintf(line,
                  sizeof(line),
                  "stereo RMS %.3f px (left %.3f, right %.3f per camera), "
                  "epipolar %.3f px\nbaseline %.3f mm +- %.3f, focal %.2f px "
                  "+- %.2f\n",
                  s.rms_px,
                  s.left_rms_px,
                  s.right_rms_px,
                  s.epipolar_px,
                  s.baseline_mm,
                  s.baseline_std_mm,
                  s.focal_px,
                  s.focal_std_px);
    out += line;
    out += "left image coverage:\n" + CoverageBars(s.left_coverage);
    out += "right image coverage:\n" + CoverageBars(s.right_coverage);
  }
  for (const auto& v : s.views) {
    if (!v.used) {
      out += "rejected " + v.left_name + " / " + v.right_name + ": " +
             v.reject_reason + "\n";
    }
  }
  for (const auto& w : s.warnings) out += "warning: " + w + "\n";
  return out;
}

}  // namespace stereocell::calib
