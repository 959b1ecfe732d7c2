// The calibration report: calib.json and the terminal summary.
//
// calib.json keys: usable, message, detector, detector_reason, rms_px,
// left_rms_px, right_rms_px, epipolar_px, baseline_mm, baseline_std_mm,
// focal_px, focal_std_px, pairs_total, pairs_used, pairs_rejected
// [{left, right, reason}], per_view [{left, right, detector, used,
// left_rms_px, right_rms_px, stereo_rms_px}], coverage {left, right:
// {x, y, size, skew, cells}}, warnings [text], rig {...}.
#pragma once

#include "stereocell/calib/stereo_calibration.h"

#include <nlohmann/json.hpp>

#include <string>

namespace stereocell::calib {

nlohmann::json CalibSummaryToJson(const CalibSummary& summary,
                                  const StereoRig& rig);

// A few lines for a person: the figures, the coverage bars, rejected pairs
// and warnings.
std::string CalibSummaryText(const CalibSummary& summary);

}  // namespace stereocell::calib
