// Stereo calibration from board pairs (chessboards, detected with both
// OpenCV detectors and a measured choice between them; ChArUco boards,
// partly visible ones too; circle grids), per-camera calibration, stereo
// calibration refining the intrinsics, automatic rejection of bad pairs,
// and a report of what real rigs get wrong.
//
// Call shape (Ceres-like): options + const inputs -> rig, plus a summary.
// Expected failures (no board found, RMS too high) are results:
// summary->usable is false and summary->message says why. Inconsistent
// input (images of different sizes) throws InvalidInput naming the files.
#pragma once

#include "stereocell/calib/board.h"
#include "stereocell/calib/coverage.h"
#include "stereocell/core/stereo_rig.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace stereocell::calib {

enum class DetectorChoice { kAuto, kClassic, kSectorBased };

struct CalibOptions {
  BoardSpec board;
  // kAuto runs both detectors and keeps the one whose corners give the
  // lower stereo RMS on the pairs both found; pairs only the other detector
  // found are added with its corners.
  DetectorChoice detector = DetectorChoice::kAuto;
  // Pairs are dropped worst first, calibration re-running after each,
  // while one breaks a rule: its stereo per-view RMS above outlier_factor
  // times the median pair's, or one camera's view error above
  // outlier_factor times that camera's median view (both also above
  // outlier_min_px), or its stereo error above unsynchronised_factor times
  // its worse camera's and 0.3 px (unsynchronised: the board moved between
  // the two exposures; on the real rigs in ../shared/data a synchronised
  // pair's ratio is 0.9-1.3, and a board moved by 1 mm gives 2.4-2.8).
  double outlier_factor = 3.0;
  double outlier_min_px = 0.2;
  double unsynchronised_factor = 2.0;
  // Fewer than this fraction of the pairs found is dropped: the rest must
  // be the consistent majority.
  double max_rejected_fraction = 0.5;
  // Fewest pairs a calibration may use.
  int min_pairs = 3;
  // A rig whose stereo RMS exceeds this is not usable (px).
  double max_rms_px = 1.0;
  // Leave-one-out estimate of the baseline and focal length uncertainty.
  bool estimate_uncertainty = true;
  // Relative leave-one-out spread above which a warning says the rig is
  // poorly determined.
  double max_relative_uncertainty = 0.01;
  int num_threads = 0;  // 0 = all cores
  bool quiet = false;   // no progress bars

  bool Check(std::string* error) const;
};

// One chessboard pair of 8-bit gray images.
struct StereoImagePair {
  std::string left_name;
  std::string right_name;
  cv::Mat left;
  cv::Mat right;
};

// Detected corners of one pair (left and right in the same board order).
struct StereoObservation {
  std::string left_name;
  std::string right_name;
  std::vector<cv::Point2f> left;
  std::vector<cv::Point2f> right;
  // The board points seen in both views (ascending ids, see board.h);
  // empty: every point, in order.
  std::vector<int> ids;
  std::string detector;  // "classic", "sb", "charuco", "circles", "given"
};

struct ViewReport {
  std::string left_name;
  std::string right_name;
  std::string detector;  // empty when no detector found the pair
  bool used = false;
  std::string reject_reason;  // empty when used
  double left_rms_px = 0;     // per-camera calibration, this view
  double right_rms_px = 0;
  double stereo_rms_px = 0;  // stereo calibration, this view
  int points = 0;            // board points seen in both views
};

struct CalibSummary {
  bool usable = false;
  std::string message;          // why not usable, or "ok"
  std::string detector;         // "classic", "sb", or "mixed"
  std::string detector_reason;  // the measurement behind the choice
  double rms_px = 0;            // stereo RMS reprojection error
  double left_rms_px = 0;       // per-camera RMS, before the stereo step
  double right_rms_px = 0;
  // Mean distance of undistorted corners to their epipolar lines, both
  // images, pixels.
  double epipolar_px = 0;
  double baseline_mm = 0;
  double baseline_std_mm = 0;  // leave-one-out; 0 when not estimated
  double focal_px = 0;         // left fx
  double focal_std_px = 0;
  int pairs_total = 0;
  int pairs_used = 0;
  std::vector<ViewReport> views;  // every pair, in input order
  Coverage left_coverage;
  Coverage right_coverage;
  std::vector<std::string> warnings;
};

// Detects the board in every pair and calibrates the rig.
StereoRig CalibrateStereo(const CalibOptions& options,
                          const std::vector<StereoImagePair>& pairs,
                          CalibSummary* summary);

// Calibrates from corners already found (also the entry point for tests
// with synthetic corners). `views` in summary follow `observations`.
StereoRig CalibrateFromObservations(
    const CalibOptions& options,
    const std::vector<StereoObservation>& observations,
    cv::Size image_size,
    CalibSummary* summary);

// Mean point-to-epipolar-line distance (pixels, both images) of the
// corners of `observations` under `rig`, after undistortion.
double MeanEpipolarDistance(const StereoRig& rig,
                            const std::vector<StereoObservation>& observations);

}  // namespace stereocell::calib
