#include "stereocell/calib/stereo_calibration.h"

#include "stereocell/core/error.h"
#include "stereocell/core/log.h"
#include "stereocell/core/options.h"
#include "stereocell/core/parallel.h"
#include "stereocell/core/progress.h"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>

namespace stereocell::calib {
namespace {

std::string Format(const char* fmt, double a) {
  char buffer[512];
  std::snprintf(buffer, sizeof(buffer), fmt, a);
  return buffer;
}

std::string Format(const char* fmt, double a, double b) {
  char buffer[512];
  std::snprintf(buffer, sizeof(buffer), fmt, a, b);
  return buffer;
}

std::string Format(const char* fmt, double a, double b, double c) {
  char buffer[512];
  std::snprintf(buffer, sizeof(buffer), fmt, a, b, c);
  return buffer;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  const auto mid = values.begin() + static_cast<long>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

// The result of one mono + stereo solve on a fixed set of views.
struct Solve {
  StereoRig rig;
  double rms_px = 0;
  double left_rms_px = 0, right_rms_px = 0;
  std::vector<double> left_view_px, right_view_px, stereo_view_px;
  // Standard deviation of each camera's fx from calibrateCamera.
  double left_focal_std_px = 0, right_focal_std_px = 0;
};

constexpr int kStereoFlags = cv::CALIB_USE_INTRINSIC_GUESS;

cv::TermCriteria Criteria() {
  return {cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 1e-6};
}

// stereoCalibrate refining the intrinsics k1 d1 k2 d2 in place, from
// their current values; returns the RMS and fills r, t, per-view errors.
double StereoStep(const std::vector<std::vector<cv::Point3f>>& object,
                  const std::vector<std::vector<cv::Point2f>>& left,
                  const std::vector<std::vector<cv::Point2f>>& right,
                  cv::Size image_size,
                  cv::Mat& k1,
                  cv::Mat& d1,
                  cv::Mat& k2,
                  cv::Mat& d2,
                  cv::Mat& r,
                  cv::Mat& t,
                  cv::Mat& per_view) {
  cv::Mat e, f;
  return cv::stereoCalibrate(object,
                             left,
                             right,
                             k1,
                             d1,
                             k2,
                             d2,
                             image_size,
                             r,
                             t,
                             e,
                             f,
                             per_view,
                             kStereoFlags,
                             Criteria());
}

// Per-camera calibration of each side, then stereo calibration refining
// the intrinsics.
Solve SolveViews(const BoardSpec& board,
                 const std::vector<StereoObservation>& views,
                 cv::Size image_size) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> left, right;
  for (const auto& v : views) {
    object.push_back(BoardCornersInBoard(board, v.ids));
    left.push_back(v.left);
    right.push_back(v.right);
  }
  Solve solve;
  StereoRig& rig = solve.rig;
  rig.image_size = image_size;
  // One camera: RMS, and the per-view errors into `view_px`.
  auto calibrate_one = [&](const std::vector<std::vector<cv::Point2f>>& pts,
                           cv::Mat& k,
                           cv::Mat& d,
                           std::vector<double>* view_px,
                           double* focal_std_px) {
    std::vector<cv::Mat> rvecs, tvecs;
    cv::Mat std_in, std_ex, per_view;
    const double rms = cv::calibrateCamera(object,
                                           pts,
                                           image_size,
                                           k,
                                           d,
                                           rvecs,
                                           tvecs,
                                           std_in,
                                           std_ex,
                                           per_view,
                                           0,
                                           Criteria());
    view_px->assign(per_view.begin<double>(), per_view.end<double>());
    *focal_std_px = std_in.empty() ? 0.0 : std_in.at<double>(0);
    return rms;
  };
  cv::Mat k1, d1, k2, d2, per_view;
  solve.left_rms_px = calibrate_one(
      left, k1, d1, &solve.left_view_px, &solve.left_focal_std_px);
  solve.right_rms_px = calibrate_one(
      right, k2, d2, &solve.right_view_px, &solve.right_focal_std_px);
  cv::Mat r, t;
  solve.rms_px = StereoStep(
      object, left, right, image_size, k1, d1, k2, d2, r, t, per_view);
  for (int i = 0; i < per_view.rows; ++i) {
    const double a = per_view.at<double>(i, 0), b = per_view.at<double>(i, 1);
    solve.stereo_view_px.push_back(std::sqrt((a * a + b * b) / 2));
  }
  rig.left.camera_matrix = cv::Matx33d(k1);
  rig.left.distortion = d1.reshape(1, 1).clone();
  rig.right.camera_matrix = cv::Matx33d(k2);
  rig.right.distortion = d2.reshape(1, 1).clone();
  rig.right_from_left_rotation = cv::Matx33d(r);
  rig.right_from_left_translation_mm =
      cv::Vec3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
  return solve;
}

// Leave-one-out (jackknife) standard errors of the baseline and left fx.
void EstimateUncertainty(const CalibOptions& options,
                         const std::vector<StereoObservation>& views,
                         const StereoRig& rig,
                         CalibSummary* summary) {
  const std::size_t n = views.size();
  if (n < 4) return;
  std::vector<double> baseline(n), focal(n);
  Progress progress("leave-one-out uncertainty", n, options.quiet);
  ParallelFor(
      n,
      [&](std::size_t skip) {
        std::vector<std::vector<cv::Point3f>> object;
        std::vector<std::vector<cv::Point2f>> left, right;
        for (std::size_t i = 0; i < n; ++i) {
          if (i == skip) continue;
          object.push_back(BoardCornersInBoard(options.board, views[i].ids));
          left.push_back(views[i].left);
          right.push_back(views[i].right);
        }
        cv::Mat k1(rig.left.camera_matrix), d1 = rig.left.distortion.clone();
        cv::Mat k2(rig.right.camera_matrix), d2 = rig.right.distortion.clone();
        k1 = k1.clone(), k2 = k2.clone();
        cv::Mat r, t, per_view;
        StereoStep(object,
                   left,
                   right,
                   rig.image_size,
                   k1,
                   d1,
                   k2,
                   d2,
                   r,
                   t,
                   per_view);
        baseline[skip] = cv::norm(t);
        focal[skip] = k1.at<double>(0, 0);
        progress.Step();
      },
      options.num_threads);
  progress.Done();
  auto jackknife = [n](const std::vector<double>& v) {
    const double mean = std::accumulate(v.begin(), v.end(), 0.0) / n;
    double ss = 0;
    for (double x : v) ss += (x - mean) * (x - mean);
    return std::sqrt(ss * (n - 1) / n);
  };
  summary->baseline_std_mm = jackknife(baseline);
  summary->focal_std_px = jackknife(focal);
}

// A pair whose two views fit each camera well but not the rig's pose
// between them: the board moved between the exposures. Above 1 when its
// stereo error exceeds unsynchronised_factor times the worse camera's and
// kUnsynchronisedMinPx (below which no pair is worth dropping).
constexpr double kUnsynchronisedMinPx = 0.3;
double UnsynchronisedScore(const CalibOptions& options,
                           double stereo_px,
                           double mono_px) {
  return stereo_px / std::max(options.unsynchronised_factor * mono_px,
                              kUnsynchronisedMinPx);
}

struct WorstPair {
  std::size_t index = 0;  // into the solve's views
  std::string reason;
};

// The view that breaks a rejection rule by the largest factor, if any:
// unsynchronised (above), a stereo error far above the median pair's, or
// one camera's error far above that camera's median view (a blurred or
// misdetected view).
std::optional<WorstPair> WorstView(const CalibOptions& options,
                                   const Solve& solve) {
  const double factor = options.outlier_factor, floor = options.outlier_min_px;
  const double stereo_limit =
      std::max(factor * Median(solve.stereo_view_px), floor);
  const double left_limit =
      std::max(factor * Median(solve.left_view_px), floor);
  const double right_limit =
      std::max(factor * Median(solve.right_view_px), floor);
  std::optional<WorstPair> worst;
  double worst_score = 1;
  for (std::size_t k = 0; k < solve.stereo_view_px.size(); ++k) {
    const double stereo = solve.stereo_view_px[k];
    const double left = solve.left_view_px[k], right = solve.right_view_px[k];
    const double mono = std::max(left, right);
    const double scores[4] = {UnsynchronisedScore(options, stereo, mono),
                              stereo / stereo_limit,
                              left / left_limit,
                              right / right_limit};
    const double score = *std::max_element(scores, scores + 4);
    if (score <= worst_score) continue;
    worst_score = score;
    // The reason: unsynchronised where that rule holds (each camera fits
    // well, so that is the cause), else the rule broken the most.
    const int rule =
        scores[0] > 1
            ? 0
            : static_cast<int>(std::max_element(scores, scores + 4) - scores);
    WorstPair pair;
    pair.index = k;
    if (rule == 0) {
      pair.reason = Format(
          "looks unsynchronised (the board moved between the two "
          "exposures): stereo error %.2f px against %.2f px per camera",
          stereo,
          mono);
    } else if (rule == 1) {
      pair.reason = Format(
          "per-view error %.3f px is an outlier (> %.3f px, the larger of "
          "%g x median and the floor)",
          stereo,
          stereo_limit,
          factor);
    } else {
      const bool is_left = rule == 2;
      pair.reason =
          std::string("the ") + (is_left ? "left" : "right") +
          Format(
              " view's error %.3f px is far above the other views' of "
              "that camera (> %.3f px, the larger of %g x median and the "
              "floor): a blurred or misdetected view",
              is_left ? left : right,
              is_left ? left_limit : right_limit,
              factor);
    }
    worst = pair;
  }
  return worst;
}

std::string PairNames(const std::vector<StereoObservation>& observations,
                      const std::vector<std::size_t>& which) {
  std::string out;
  for (std::size_t i : which) {
    if (!out.empty()) out += ", ";
    out += observations[i].left_name + " / " + observations[i].right_name;
  }
  return out;
}

void AddWarnings(const CalibOptions& options,
                 const StereoRig& rig,
                 CalibSummary* summary) {
  auto& warnings = summary->warnings;
  const double tx = rig.right_from_left_translation_mm[0];
  if (tx > 0) {
    warnings.push_back(Format(
        "the 'left' images come from the camera that is physically on the "
        "right (T.x = %+.2f mm > 0): disparities would be negative; run "
        "again with --swap",
        tx));
  }
  if (summary->baseline_std_mm >
      options.max_relative_uncertainty * summary->baseline_mm) {
    warnings.push_back(Format(
        "baseline is poorly determined: %.2f mm +- %.2f mm (leave-one-out); "
        "add pairs with the board tilted and at other distances",
        summary->baseline_mm,
        summary->baseline_std_mm));
  }
  if (summary->focal_std_px >
      options.max_relative_uncertainty * summary->focal_px) {
    warnings.push_back(
        Format("focal length is poorly determined: %.1f px +- %.1f px "
               "(leave-one-out); add pairs with the board tilted towards the "
               "image corners",
               summary->focal_px,
               summary->focal_std_px));
  }
  // A pair dropped says so in its reject_reason; one still used was kept
  // only because fewer than min_pairs would be left without it.
  for (const auto& view : summary->views) {
    const double mono = std::max(view.left_rms_px, view.right_rms_px);
    if (view.used &&
        UnsynchronisedScore(options, view.stereo_rms_px, mono) > 1) {
      warnings.push_back("pair " + view.left_name + " / " + view.right_name +
                         " looks unsynchronised: " +
                         Format("stereo error %.2f px against %.2f px per "
                                "camera",
                                view.stereo_rms_px,
                                mono));
    }
  }
  const double cells =
      std::min(summary->left_coverage.cells, summary->right_coverage.cells);
  if (cells < 0.5) {
    warnings.push_back(Format(
        "the corners cover only %.0f%% of the image: lens distortion near "
        "the edges is extrapolated; add pairs with the board near the image "
        "corners",
        100 * cells));
  }
  if (summary->pairs_used < 8) {
    warnings.push_back("only " + std::to_string(summary->pairs_used) +
                       " pairs were used: 10-20 varied pairs give a "
                       "well-determined rig");
  }
}

}  // namespace

bool CalibOptions::Check(std::string* error) const {
  if (!board.Check(error)) return false;
  if (!(outlier_factor > 1)) {
    return ViolatedConstraint(error,
                              "CalibOptions",
                              "outlier_factor",
                              outlier_factor,
                              "outlier_factor > 1");
  }
  if (!(unsynchronised_factor > 1)) {
    return ViolatedConstraint(error,
                              "CalibOptions",
                              "unsynchronised_factor",
                              unsynchronised_factor,
                              "unsynchronised_factor > 1");
  }
  if (!(outlier_min_px > 0)) {
    return ViolatedConstraint(error,
                              "CalibOptions",
                              "outlier_min_px",
                              outlier_min_px,
                              "outlier_min_px > 0");
  }
  if (!(max_rejected_fraction >= 0 && max_rejected_fraction < 1)) {
    return ViolatedConstraint(error,
                              "CalibOptions",
                              "max_rejected_fraction",
                              max_rejected_fraction,
                              "0 <= max_rejected_fraction < 1");
  }
  if (min_pairs < 3) {
    return ViolatedConstraint(
        error, "CalibOptions", "min_pairs", min_pairs, "min_pairs >= 3");
  }
  if (!(max_rms_px > 0)) {
    return ViolatedConstraint(
        error, "CalibOptions", "max_rms_px", max_rms_px, "max_rms_px > 0");
  }
  return true;
}

double MeanEpipolarDistance(
    const StereoRig& rig, const std::vector<StereoObservation>& observations) {
  // F between the undistorted pixel coordinates of both cameras.
  const cv::Matx33d& k1 = rig.left.camera_matrix;
  const cv::Matx33d& k2 = rig.right.camera_matrix;
  const cv::Vec3d& t = rig.right_from_left_translation_mm;
  const cv::Matx33d tx(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0);
  const cv::Matx33d f =
      k2.inv().t() * tx * rig.right_from_left_rotation * k1.inv();
  double sum = 0;
  std::size_t count = 0;
  for (const auto& obs : observations) {
    std::vector<cv::Point2f> left, right;
    cv::undistortPoints(
        obs.left, left, k1, rig.left.distortion, cv::noArray(), k1);
    cv::undistortPoints(
        obs.right, right, k2, rig.right.distortion, cv::noArray(), k2);
    for (std::size_t i = 0; i < left.size(); ++i) {
      const cv::Vec3d xl(left[i].x, left[i].y, 1),
          xr(right[i].x, right[i].y, 1);
      const cv::Vec3d line_r = f * xl;      // in the right image
      const cv::Vec3d line_l = f.t() * xr;  // in the left image
      sum += std::abs(xr.dot(line_r)) / std::hypot(line_r[0], line_r[1]);
      sum += std::abs(xl.dot(line_l)) / std::hypot(line_l[0], line_l[1]);
      count += 2;
    }
  }
  return count ? sum / static_cast<double>(count) : 0.0;
}

StereoRig CalibrateFromObservations(
    const CalibOptions& options,
    const std::vector<StereoObservation>& observations,
    cv::Size image_size,
    CalibSummary* summary) {
  CheckOptionsOrThrow(options);
  STEREOCELL_CHECK(summary != nullptr);
  summary->pairs_total = static_cast<int>(observations.size());
  summary->views.clear();
  for (const auto& obs : observations) {
    ViewReport view;
    view.left_name = obs.left_name;
    view.right_name = obs.right_name;
    view.detector = obs.detector;
    view.points = static_cast<int>(obs.left.size());
    view.used = true;
    summary->views.push_back(view);
    const std::size_t expected =
        obs.ids.empty() ? static_cast<std::size_t>(options.board.corner_count())
                        : obs.ids.size();
    STEREOCELL_CHECK(obs.left.size() == expected &&
                     obs.right.size() == obs.left.size())
        << "observation " << obs.left_name << " has the wrong corner count";
  }
  // `active` indexes the used observations. A pair whose corners repeat an
  // earlier pair's (within 0.5 px RMS on both sides) adds no information
  // but would make the views look more numerous and the leave-one-out
  // spread smaller than it is.
  std::vector<std::size_t> active;
  auto rms_distance = [](const std::vector<cv::Point2f>& a,
                         const std::vector<cv::Point2f>& b) {
    double ss = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const cv::Point2f d = a[i] - b[i];
      ss += d.dot(d);
    }
    return std::sqrt(ss / static_cast<double>(a.size()));
  };
  for (std::size_t i = 0; i < observations.size(); ++i) {
    std::optional<std::size_t> same;
    for (std::size_t j : active) {
      if (observations[i].ids != observations[j].ids) continue;
      if (rms_distance(observations[i].left, observations[j].left) < 0.5 &&
          rms_distance(observations[i].right, observations[j].right) < 0.5) {
        same = j;
        break;
      }
    }
    if (same) {
      summary->views[i].used = false;
      summary->views[i].reject_reason = "the board is where it is in " +
                                        observations[*same].left_name +
                                        " (a duplicate view adds nothing)";
    } else {
      active.push_back(i);
    }
  }
  // Worst first: each round solves on the active pairs, scores every pair
  // against the rules below and drops the single worst that breaks one,
  // until none does. One at a time, because a bad pair inflates the others'
  // stereo errors while it is in the solve.
  const std::vector<std::size_t> found = active;
  std::vector<std::size_t> dropped;  // by the rules, in the order dropped
  Solve solve;
  // A pair that breaks a rule but stays: too few would be left without it.
  std::optional<std::size_t> still_bad;
  std::string still_bad_reason;
  for (;;) {
    if (static_cast<int>(active.size()) < options.min_pairs) {
      summary->usable = false;
      summary->message =
          "only " + std::to_string(active.size()) +
          (active.size() == 1 ? " usable pair" : " usable pairs") +
          ", at least " + std::to_string(options.min_pairs) + " are needed";
      summary->pairs_used = static_cast<int>(active.size());
      return {};
    }
    std::vector<StereoObservation> views;
    views.reserve(active.size());
    for (std::size_t i : active) views.push_back(observations[i]);
    solve = SolveViews(options.board, views, image_size);
    for (std::size_t k = 0; k < active.size(); ++k) {
      ViewReport& view = summary->views[active[k]];
      view.left_rms_px = solve.left_view_px[k];
      view.right_rms_px = solve.right_view_px[k];
      view.stereo_rms_px = solve.stereo_view_px[k];
    }
    const auto worst = WorstView(options, solve);
    if (!worst) break;
    if (static_cast<int>(active.size()) <= options.min_pairs ||
        static_cast<double>(dropped.size() + 1) >=
            options.max_rejected_fraction * static_cast<double>(found.size())) {
      still_bad = active[worst->index];
      still_bad_reason = worst->reason;
      break;
    }
    ViewReport& view = summary->views[active[worst->index]];
    view.used = false;
    view.reject_reason = worst->reason;
    dropped.push_back(active[worst->index]);
    active.erase(active.begin() + static_cast<long>(worst->index));
  }
  std::vector<StereoObservation> used;
  used.reserve(active.size());
  for (std::size_t i : active) used.push_back(observations[i]);
  StereoRig rig = solve.rig;
  rig.source = "stereocell calibrate";
  summary->pairs_used = static_cast<int>(used.size());
  summary->rms_px = solve.rms_px;
  summary->left_rms_px = solve.left_rms_px;
  summary->right_rms_px = solve.right_rms_px;
  summary->epipolar_px = MeanEpipolarDistance(rig, used);
  summary->baseline_mm = rig.baseline_mm();
  summary->focal_px = rig.left.fx();
  const double focal_std = std::max(solve.left_focal_std_px / rig.left.fx(),
                                    solve.right_focal_std_px / rig.right.fx());
  std::vector<std::vector<cv::Point2f>> left, right;
  for (const auto& obs : used) {
    left.push_back(obs.left);
    right.push_back(obs.right);
  }
  summary->left_coverage =
      ComputeCoverage(left, options.board.cols, options.board.rows, image_size);
  summary->right_coverage = ComputeCoverage(
      right, options.board.cols, options.board.rows, image_size);
  if (options.estimate_uncertainty) {
    EstimateUncertainty(options, used, rig, summary);
  }
  AddWarnings(options, rig, summary);
  // What leaving pairs out cost in image coverage: the corners of every
  // pair found against those of the pairs kept.
  double found_cells = 1;
  if (!dropped.empty()) {
    std::vector<std::vector<cv::Point2f>> all_left, all_right;
    for (std::size_t i : found) {
      all_left.push_back(observations[i].left);
      all_right.push_back(observations[i].right);
    }
    found_cells = std::min(
        ComputeCoverage(
            all_left, options.board.cols, options.board.rows, image_size)
            .cells,
        ComputeCoverage(
            all_right, options.board.cols, options.board.rows, image_size)
            .cells);
  }
  const double kept_cells =
      std::min(summary->left_coverage.cells, summary->right_coverage.cells);
  std::string error;
  if (!rig.Check(&error)) {
    summary->usable = false;
    summary->message = "calibration produced an invalid rig: " + error;
  } else if (still_bad) {
    summary->usable = false;
    summary->message =
        "too few consistent pairs: after leaving out " +
        std::to_string(dropped.size()) + " of the " +
        std::to_string(found.size()) + " pairs found" +
        (dropped.empty() ? std::string()
                         : " (" + PairNames(observations, dropped) + ")") +
        ", " + PairNames(observations, {*still_bad}) +
        " still breaks a rule: " + still_bad_reason +
        "; retake these pairs (at least " + std::to_string(options.min_pairs) +
        " pairs, and more than half of those found, must agree)";
  } else if (!dropped.empty() && kept_cells < 0.5 * found_cells) {
    summary->usable = false;
    summary->message = Format(
                           "leaving out the pairs that break a rule leaves the "
                           "corners covering "
                           "%.0f%% of the image, against %.0f%% with them: ",
                           100 * kept_cells,
                           100 * found_cells) +
                       "retake " + PairNames(observations, dropped);
  } else if (focal_std > 0.02) {
    summary->usable = false;
    summary->message = Format(
        "the views are too alike to determine the lenses (focal length "
        "uncertain by %.1f %%); take pairs with the board tilted, near the "
        "image corners and at other distances",
        100 * focal_std);
  } else if (summary->rms_px > options.max_rms_px) {
    summary->usable = false;
    summary->message = Format(
        "stereo RMS %.2f px exceeds the limit of %.2f px: check --board "
        "(inner corners), --square-mm, and that the pairs were taken at the "
        "same instant",
        summary->rms_px,
        options.max_rms_px);
  } else {
    summary->usable = true;
    summary->message = "ok";
  }
  return rig;
}

namespace {

// Makes the right corners follow the left ones' board order: a detector may
// return a view's corners starting from the opposite end of the board.
void AlignOrder(const std::vector<cv::Point2f>& left,
                std::vector<cv::Point2f>& right) {
  const cv::Point2f dl = left.back() - left.front();
  const cv::Point2f dr = right.back() - right.front();
  if (dl.dot(dr) < 0) std::reverse(right.begin(), right.end());
}

struct Detection {
  std::optional<BoardPoints> corners;
  BoardCheck check = BoardCheck::kOk;  // of the corners found, if any
};

// The points two views share, as (left, right, ids); all of them when
// both views hold the whole board.
std::optional<StereoObservation> SharedPoints(const BoardPoints& left,
                                              const BoardPoints& right,
                                              int cols) {
  StereoObservation obs;
  if (left.ids.empty() && right.ids.empty()) {
    obs.left = left.points;
    obs.right = right.points;
    return obs;
  }
  // A whole board's ids are 0..n-1.
  auto id_at = [](const BoardPoints& b, std::size_t i) {
    return b.ids.empty() ? static_cast<int>(i) : b.ids[i];
  };
  std::size_t i = 0, j = 0;
  while (i < left.points.size() && j < right.points.size()) {
    const int a = id_at(left, i), b = id_at(right, j);
    if (a == b) {
      obs.left.push_back(left.points[i++]);
      obs.right.push_back(right.points[j++]);
      obs.ids.push_back(a);
    } else if (a < b) {
      ++i;
    } else {
      ++j;
    }
  }
  if (!UsablePointIds(obs.ids, cols)) return std::nullopt;
  return obs;
}

}  // namespace

StereoRig CalibrateStereo(const CalibOptions& options,
                          const std::vector<StereoImagePair>& pairs,
                          CalibSummary* summary) {
  CheckOptionsOrThrow(options);
  STEREOCELL_CHECK(summary != nullptr);
  *summary = CalibSummary();
  if (pairs.empty()) throw InvalidInput("no calibration pairs given");
  const cv::Size size = pairs[0].left.size();
  for (const auto& pair : pairs) {
    for (const auto& [name, image] :
         {std::pair{&pair.left_name, &pair.left},
          std::pair{&pair.right_name, &pair.right}}) {
      if (image->size() != size) {
        throw InvalidInput("'" + *name + "' is " + std::to_string(image->cols) +
                           "x" + std::to_string(image->rows) + " but '" +
                           pairs[0].left_name + "' is " +
                           std::to_string(size.width) + "x" +
                           std::to_string(size.height) +
                           ": all calibration images must have one size");
      }
      STEREOCELL_CHECK(image->type() == CV_8UC1)
          << "calibration images must be 8-bit gray";
    }
  }
  std::vector<Detector> detectors;
  const bool chessboard = options.board.type == BoardType::kChessboard;
  if (!chessboard) {
    detectors = DetectorsFor(options.board);
  } else {
    if (options.detector != DetectorChoice::kSectorBased) {
      detectors.push_back(Detector::kClassic);
    }
    if (options.detector != DetectorChoice::kClassic) {
      detectors.push_back(Detector::kSectorBased);
    }
  }
  // detections[d][2 * pair + side]
  const std::size_t images = 2 * pairs.size();
  std::vector<std::vector<Detection>> detections(
      detectors.size(), std::vector<Detection>(images));
  std::vector<std::vector<char>> searched(detectors.size(),
                                          std::vector<char>(images, 0));
  // Runs detector d on both images of the given pairs, once per image.
  auto detect = [&](std::size_t d, const std::vector<std::size_t>& which) {
    std::vector<std::size_t> todo;
    for (std::size_t p : which) {
      for (std::size_t i : {2 * p, 2 * p + 1}) {
        if (!searched[d][i]) todo.push_back(i);
      }
    }
    if (todo.empty()) return;
    const auto start = std::chrono::steady_clock::now();
    Progress progress(std::string(chessboard ? "detecting chessboards ("
                                             : "detecting boards (") +
                          DetectorName(detectors[d]) + ")",
                      todo.size(),
                      options.quiet);
    ParallelFor(
        todo.size(),
        [&](std::size_t k) {
          const std::size_t i = todo[k];
          const StereoImagePair& pair = pairs[i / 2];
          const cv::Mat& image = i % 2 == 0 ? pair.left : pair.right;
          Detection& det = detections[d][i];
          det.corners = DetectBoardPoints(image, options.board, detectors[d]);
          if (det.corners && chessboard) {
            det.check =
                CheckDetectedBoard(image, options.board, det.corners->points);
            if (det.check != BoardCheck::kOk) det.corners.reset();
          }
          searched[d][i] = 1;
          progress.Step();
        },
        options.num_threads);
    progress.Done();
    spdlog::debug("{} detector on {} images: {:.0f} ms",
                  DetectorName(detectors[d]),
                  todo.size(),
                  std::chrono::duration<double, std::milli>(
                      std::chrono::steady_clock::now() - start)
                      .count());
  };
  auto shared = [&](std::size_t d, std::size_t p) {
    const auto& l = detections[d][2 * p].corners;
    const auto& r = detections[d][2 * p + 1].corners;
    return l && r ? SharedPoints(*l, *r, options.board.cols) : std::nullopt;
  };
  auto pair_found = [&](std::size_t d, std::size_t p) {
    return shared(d, p).has_value();
  };
  auto observation = [&](std::size_t d, std::size_t p) {
    StereoObservation obs = *shared(d, p);
    obs.left_name = pairs[p].left_name;
    obs.right_name = pairs[p].right_name;
    obs.detector = DetectorName(detectors[d]);
    if (obs.ids.empty()) AlignOrder(obs.left, obs.right);
    return obs;
  };
  std::vector<std::size_t> all(pairs.size());
  std::iota(all.begin(), all.end(), 0);
  auto found_by = [&](std::size_t d) {
    std::vector<std::size_t> found;
    for (std::size_t p = 0; p < pairs.size(); ++p) {
      if (pair_found(d, p)) found.push_back(p);
    }
    return found;
  };
  // Choose the primary detector. The classic detector is fast (~5 ms an
  // image here) and the sector-based one slow (~200 ms), so the choice is
  // measured on a sample of pairs: the stereo RMS of the same views with
  // either detector's corners. The slow detector then runs on every pair
  // only if it won, and otherwise just on the pairs the classic one missed.
  std::size_t primary = 0;
  if (detectors.size() == 1) {
    detect(0, all);
    summary->detector_reason =
        chessboard ? "chosen with --detector"
                   : std::string("the ") + BoardTypeName(options.board.type) +
                         " board's own";
  } else {
    detect(0, all);
    const std::vector<std::size_t> classic = found_by(0);
    constexpr std::size_t kComparePairs = 6;
    if (static_cast<int>(classic.size()) >= options.min_pairs) {
      std::vector<std::size_t> sample;
      const std::size_t n = std::min(kComparePairs, classic.size());
      for (std::size_t k = 0; k < n; ++k) {
        sample.push_back(classic[k * classic.size() / n]);
      }
      detect(1, sample);
      std::vector<std::size_t> common;
      for (std::size_t p : sample) {
        if (pair_found(1, p)) common.push_back(p);
      }
      if (static_cast<int>(common.size()) >= options.min_pairs) {
        double rms[2];
        for (std::size_t d = 0; d < 2; ++d) {
          std::vector<StereoObservation> views;
          views.reserve(common.size());
          for (std::size_t p : common) views.push_back(observation(d, p));
          rms[d] = SolveViews(options.board, views, size).rms_px;
        }
        primary = rms[1] < rms[0] ? 1 : 0;
        char reason[256];
        std::snprintf(reason,
                      sizeof(reason),
                      "on %zu sample pairs both detectors found, stereo RMS "
                      "classic %.3f px, sb %.3f px",
                      common.size(),
                      rms[0],
                      rms[1]);
        summary->detector_reason = reason;
      } else {
        summary->detector_reason =
            "sb found too few of the sample pairs; kept classic";
      }
    } else {
      primary = 1;
      summary->detector_reason = "classic found only " +
                                 std::to_string(classic.size()) +
                                 " pairs; used sb";
    }
    if (primary == 1) {
      detect(1, all);
    } else {
      std::vector<std::size_t> missed;
      for (std::size_t p = 0; p < pairs.size(); ++p) {
        if (!pair_found(0, p)) missed.push_back(p);
      }
      detect(1, missed);
    }
  }
  std::vector<StereoObservation> observations;
  std::vector<ViewReport> not_found;  // pairs no detector found, by index
  std::vector<std::size_t> observation_pair;
  std::size_t sub_grids = 0;
  bool mixed = false;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    std::optional<std::size_t> chosen;
    if (pair_found(primary, p)) {
      chosen = primary;
    } else {
      for (std::size_t d = 0; d < detectors.size(); ++d) {
        if (pair_found(d, p)) chosen = d;
      }
    }
    if (chosen) {
      mixed |= *chosen != primary;
      observations.push_back(observation(*chosen, p));
      observation_pair.push_back(p);
      continue;
    }
    bool left_found = false, right_found = false, sub_grid = false,
         irregular = false;
    for (std::size_t d = 0; d < detectors.size(); ++d) {
      for (std::size_t i : {2 * p, 2 * p + 1}) {
        sub_grid |= detections[d][i].check == BoardCheck::kSubGrid;
        irregular |= detections[d][i].check == BoardCheck::kIrregular;
      }
      left_found |= detections[d][2 * p].corners.has_value();
      right_found |= detections[d][2 * p + 1].corners.has_value();
    }
    sub_grids += sub_grid;
    ViewReport view;
    view.left_name = pairs[p].left_name;
    view.right_name = pairs[p].right_name;
    const std::string board = std::to_string(options.board.cols) + "x" +
                              std::to_string(options.board.rows);
    if (!chessboard) {
      const std::string what = BoardDescription(options.board);
      view.reject_reason =
          left_found && right_found
              ? "the two views share fewer than " +
                    std::to_string(kMinCharucoCorners) +
                    " identified corners (or only one row or column)"
          : !left_found && !right_found
              ? "no " + what + " found in either image"
              : "no " + what + " found in the " +
                    std::string(left_found ? "right" : "left") + " image";
    } else if (sub_grid) {
      view.reject_reason =
          "the chessboard continues past the " + board +
          " corners found: the board is larger than --board (which counts "
          "inner corners)";
    } else if (irregular && !(left_found && right_found)) {
      view.reject_reason = "the corners found do not form a regular " + board +
                           " grid (is --board right?)";
    } else if (!left_found && !right_found) {
      view.reject_reason = "no " + board + " board found in either image";
    } else {
      view.reject_reason = "no " + board + " board found in the " +
                           std::string(left_found ? "right" : "left") +
                           " image";
    }
    not_found.push_back(view);
  }
  summary->detector = mixed ? "mixed" : DetectorName(detectors[primary]);
  const std::string board = std::to_string(options.board.cols) + "x" +
                            std::to_string(options.board.rows);
  StereoRig rig;
  if (observations.empty()) {
    summary->pairs_total = static_cast<int>(pairs.size());
    summary->views = not_found;
    summary->usable = false;
    if (sub_grids > 0) {
      summary->message =
          "in " + std::to_string(sub_grids) + " of " +
          std::to_string(pairs.size()) +
          " pairs the chessboard continues "
          "past the " +
          board +
          " corners found: --board must give the "
          "board's inner corners (squares - 1 in each direction)";
    } else if (!chessboard) {
      summary->message =
          "no " + BoardDescription(options.board) + " found in any of the " +
          std::to_string(pairs.size()) + " pairs" +
          (options.board.type == BoardType::kCharuco
               ? ": --board counts squares, and --dictionary and --marker-mm "
                 "must match the printed board"
               : ": --board counts circles per row and column as OpenCV "
                 "does (an asymmetric grid 4x11)");
    } else {
      summary->message =
          "no " + board + " chessboard found in any of the " +
          std::to_string(pairs.size()) +
          " pairs: --board counts inner corners (where four squares meet, "
          "squares - 1 in each direction), e.g. 9x6 for 10x7 squares";
    }
    return rig;
  }
  rig = CalibrateFromObservations(options, observations, size, summary);
  // Merge the reports of found and not-found pairs back into input order.
  std::vector<ViewReport> views(pairs.size());
  for (std::size_t k = 0; k < observations.size(); ++k) {
    views[observation_pair[k]] = summary->views[k];
  }
  std::size_t next = 0;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    if (std::find(observation_pair.begin(), observation_pair.end(), p) ==
        observation_pair.end()) {
      views[p] = not_found[next++];
    }
  }
  summary->views = views;
  summary->pairs_total = static_cast<int>(pairs.size());
  if (sub_grids * 2 > pairs.size()) {
    summary->usable = false;
    summary->message = "in " + std::to_string(sub_grids) + " of " +
                       std::to_string(pairs.size()) +
                       " pairs the chessboard continues past "
                       "the " +
                       board +
                       " corners found: --board must give the board's "
                       "inner corners (squares - 1 in each direction)";
  }
  return rig;
}

}  // namespace stereocell::calib
