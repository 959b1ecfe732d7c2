#include "stereocell/calib/stereo_calibration.h"

#include "stereocell/calib/calib_report.h"
#include "stereocell/calib/image_pairs.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "tests/testing/testing.h"
#include <algorithm>
#include <filesystem>
#include <random>

namespace stereocell::calib {
namespace {

struct SyntheticRig {
  StereoRig truth;
  std::vector<StereoObservation> observations;
};

// Projects a 9x6 board (25 mm squares) at random poses 400-900 mm in front
// of a known rig through its distortion, with Gaussian corner noise. In
// the views `moved`, the board moved by `moved_mm` in a random direction
// and turned by moved_mm * 0.2 degrees before the right exposure.
SyntheticRig MakeSyntheticViews(int views,
                                double noise_px,
                                unsigned seed,
                                const std::vector<int>& moved = {},
                                double moved_mm = 0) {
  SyntheticRig out;
  StereoRig& rig = out.truth;
  rig.image_size = {1280, 960};
  rig.left.camera_matrix = {1100.0, 0, 652.3, 0, 1098.5, 471.8, 0, 0, 1};
  rig.left.distortion =
      (cv::Mat_<double>(1, 5) << -0.21, 0.11, 0.0012, -0.0007, -0.02);
  rig.right.camera_matrix = {1092.0, 0, 628.9, 0, 1091.2, 489.4, 0, 0, 1};
  rig.right.distortion =
      (cv::Mat_<double>(1, 5) << -0.19, 0.08, -0.0009, 0.0011, 0.0);
  cv::Rodrigues(cv::Vec3d(0.012, -0.031, 0.006), rig.right_from_left_rotation);
  rig.right_from_left_translation_mm = {-75.0, 0.8, -1.1};
  BoardSpec board;
  board.cols = 9, board.rows = 6, board.square_mm = 25;
  const auto object = BoardCornersInBoard(board);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1, 1);
  std::normal_distribution<double> noise(0, noise_px);
  auto inside = [&](const std::vector<cv::Point2f>& pts) {
    for (const auto& p : pts) {
      if (p.x < 5 || p.y < 5 || p.x > rig.image_size.width - 6 ||
          p.y > rig.image_size.height - 6)
        return false;
    }
    return true;
  };
  while (static_cast<int>(out.observations.size()) < views) {
    const double z = 650 + 250 * uni(rng);
    const cv::Vec3d rvec(0.5 * uni(rng), 0.5 * uni(rng), 0.3 * uni(rng));
    // Board centre anywhere in the left field of view.
    const cv::Vec3d centre(0.35 * z * uni(rng), 0.25 * z * uni(rng), z);
    cv::Matx33d board_rot;
    cv::Rodrigues(rvec, board_rot);
    const cv::Vec3d half(4 * 25.0, 2.5 * 25.0, 0);
    const cv::Vec3d tvec = centre - board_rot * half;
    std::vector<cv::Point2f> left, right;
    cv::projectPoints(
        object, rvec, tvec, rig.left.camera_matrix, rig.left.distortion, left);
    cv::Matx33d right_board_rot = board_rot;
    cv::Vec3d right_tvec = tvec;
    const int index = static_cast<int>(out.observations.size());
    if (std::find(moved.begin(), moved.end(), index) != moved.end()) {
      const cv::Vec3d axis =
          cv::normalize(cv::Vec3d(uni(rng), uni(rng), uni(rng)));
      const cv::Vec3d direction =
          cv::normalize(cv::Vec3d(uni(rng), uni(rng), uni(rng)));
      cv::Matx33d turn;
      cv::Rodrigues(axis * (moved_mm * 0.2 * CV_PI / 180), turn);
      // Turned about the board's centre, then shifted.
      right_board_rot = turn * board_rot;
      right_tvec = centre + moved_mm * direction - turn * (centre - tvec);
    }
    cv::Matx33d r2 = rig.right_from_left_rotation * right_board_rot;
    cv::Vec3d t2 = rig.right_from_left_rotation * right_tvec +
                   rig.right_from_left_translation_mm;
    cv::Vec3d rvec2;
    cv::Rodrigues(r2, rvec2);
    cv::projectPoints(object,
                      rvec2,
                      t2,
                      rig.right.camera_matrix,
                      rig.right.distortion,
                      right);
    if (!inside(left) || !inside(right)) continue;
    for (auto& p : left) p += cv::Point2f(noise(rng), noise(rng));
    for (auto& p : right) p += cv::Point2f(noise(rng), noise(rng));
    StereoObservation obs;
    obs.left_name = "left" + std::to_string(out.observations.size());
    obs.right_name = "right" + std::to_string(out.observations.size());
    obs.left = left;
    obs.right = right;
    obs.detector = "given";
    out.observations.push_back(obs);
  }
  return out;
}

// Options matching MakeSyntheticViews' board.
CalibOptions SyntheticOptions() {
  CalibOptions options;
  options.board = ParseBoardSize("9x6", 25);
  options.quiet = true;
  return options;
}

// Expects `rig` within the tolerances of a clean set: focal length and
// baseline within 0.5 %, principal points within 2 px.
void ExpectNearTruth(const StereoRig& rig, const StereoRig& truth) {
  EXPECT_NEAR(rig.left.fx(), truth.left.fx(), 0.005 * truth.left.fx());
  EXPECT_NEAR(rig.right.fy(), truth.right.fy(), 0.005 * truth.right.fy());
  EXPECT_NEAR(
      rig.baseline_mm(), truth.baseline_mm(), 0.005 * truth.baseline_mm());
  EXPECT_NEAR(rig.left.cx(), truth.left.cx(), 2.0);
  EXPECT_NEAR(rig.left.cy(), truth.left.cy(), 2.0);
  EXPECT_NEAR(rig.right.cx(), truth.right.cx(), 2.0);
  EXPECT_NEAR(rig.right.cy(), truth.right.cy(), 2.0);
}

TEST(StereoCalibration, RecoversAKnownRigFromNoisySyntheticCorners) {
  const SyntheticRig synthetic = MakeSyntheticViews(15, 0.1, 7);
  const CalibOptions options = SyntheticOptions();
  CalibSummary summary;
  const StereoRig rig = CalibrateFromObservations(
      options, synthetic.observations, synthetic.truth.image_size, &summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  ExpectNearTruth(rig, synthetic.truth);
  // With 0.1 px noise per coordinate the RMS is about 0.1 * sqrt(2).
  EXPECT_LT(summary.rms_px, 0.2);
  EXPECT_LT(summary.epipolar_px, 0.15);
  EXPECT_EQ(summary.pairs_used, 15);
  EXPECT_GT(summary.baseline_std_mm, 0.0);
}

TEST(StereoCalibration, DropsAPairThatIsNotSynchronised) {
  SyntheticRig synthetic = MakeSyntheticViews(12, 0.1, 11);
  // Move the right corners of one pair as if the board moved between the
  // two exposures.
  for (auto& p : synthetic.observations[4].right) p += cv::Point2f(0, 6.0f);
  const CalibOptions options = SyntheticOptions();
  CalibSummary summary;
  const StereoRig rig = CalibrateFromObservations(
      options, synthetic.observations, synthetic.truth.image_size, &summary);
  ASSERT_TRUE(summary.usable);
  EXPECT_FALSE(summary.views[4].used);
  EXPECT_FALSE(summary.views[4].reject_reason.empty());
  EXPECT_EQ(summary.pairs_used, 11);
  EXPECT_NEAR(rig.baseline_mm(),
              synthetic.truth.baseline_mm(),
              0.005 * synthetic.truth.baseline_mm());
}

// Five of twenty pairs taken while the board moved (1-3 mm, a few tenths
// of a degree: a stereo error of 1-2 px against 0.15 px per camera, as a
// real rig with free-running cameras gives) are dropped, named, and the
// rig is that of the clean pairs.
TEST(StereoCalibration, DropsEveryUnsynchronisedPairAndNamesIt) {
  const std::vector<int> moved = {2, 6, 9, 13, 17};
  for (double moved_mm : {1.0, 3.0, 20.0}) {
    SCOPED_TRACE("board moved " + std::to_string(moved_mm) + " mm");
    const SyntheticRig synthetic =
        MakeSyntheticViews(20, 0.1, 21, moved, moved_mm);
    CalibOptions options = SyntheticOptions();
    options.estimate_uncertainty = false;  // not what is tested; 15 solves
    CalibSummary summary;
    const StereoRig rig = CalibrateFromObservations(
        options, synthetic.observations, synthetic.truth.image_size, &summary);
    ASSERT_TRUE(summary.usable) << summary.message;
    EXPECT_EQ(summary.pairs_used, 15);
    for (int i = 0; i < 20; ++i) {
      const bool is_moved =
          std::find(moved.begin(), moved.end(), i) != moved.end();
      EXPECT_EQ(summary.views[i].used, !is_moved) << "pair " << i;
      if (is_moved) {
        EXPECT_NE(summary.views[i].reject_reason.find("unsynchronised"),
                  std::string::npos)
            << summary.views[i].reject_reason;
      }
    }
    const std::string text = CalibSummaryText(summary);
    EXPECT_NE(text.find("rejected left13 / right13: looks unsynchronised"),
              std::string::npos)
        << text;
    EXPECT_LT(summary.rms_px, 0.2);
    ExpectNearTruth(rig, synthetic.truth);
  }
}

// A view blurred in one camera (its corners 1 px off at random) is dropped
// for that camera's error, not for the pair's stereo error.
TEST(StereoCalibration, DropsAViewFarWorseInOneCamera) {
  SyntheticRig synthetic = MakeSyntheticViews(15, 0.1, 5);
  std::mt19937 rng(3);
  std::normal_distribution<float> blur(0, 1.0f);
  for (auto& p : synthetic.observations[8].left) {
    p += cv::Point2f(blur(rng), blur(rng));
  }
  CalibSummary summary;
  const StereoRig rig = CalibrateFromObservations(SyntheticOptions(),
                                                  synthetic.observations,
                                                  synthetic.truth.image_size,
                                                  &summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  EXPECT_EQ(summary.pairs_used, 14);
  EXPECT_FALSE(summary.views[8].used);
  EXPECT_NE(summary.views[8].reject_reason.find("the left view's error"),
            std::string::npos)
      << summary.views[8].reject_reason;
  ExpectNearTruth(rig, synthetic.truth);
}

// When the pairs that break a rule are the majority, no rig is written and
// the message names them.
TEST(StereoCalibration, RefusesWhenMostPairsAreUnsynchronisedAndNamesThem) {
  const std::vector<int> moved = {0, 1, 2, 3, 4, 5, 6};
  const SyntheticRig synthetic = MakeSyntheticViews(10, 0.1, 9, moved, 3.0);
  CalibSummary summary;
  CalibrateFromObservations(SyntheticOptions(),
                            synthetic.observations,
                            synthetic.truth.image_size,
                            &summary);
  EXPECT_FALSE(summary.usable);
  EXPECT_NE(summary.message.find("too few consistent pairs"), std::string::npos)
      << summary.message;
  EXPECT_NE(summary.message.find(" / right"), std::string::npos)
      << summary.message;
}

// Views that show part of the board (as ChArUco gives them: the points
// seen, with their ids), mixed with whole ones, calibrate the same rig;
// a view whose ids lie on one diagonal line cannot pose the board.
TEST(StereoCalibration, PartialViewsWithIdsRecoverTheRig) {
  SyntheticRig synthetic = MakeSyntheticViews(15, 0.1, 17);
  std::mt19937 rng(5);
  for (std::size_t v = 0; v < synthetic.observations.size(); v += 2) {
    StereoObservation& obs = synthetic.observations[v];
    // Keep a random 60 % of the 54 corners, in id order.
    StereoObservation part = obs;
    part.left.clear(), part.right.clear(), part.ids.clear();
    for (int id = 0; id < 54; ++id) {
      if (std::uniform_real_distribution<double>(0, 1)(rng) < 0.6) {
        part.ids.push_back(id);
        part.left.push_back(obs.left[static_cast<std::size_t>(id)]);
        part.right.push_back(obs.right[static_cast<std::size_t>(id)]);
      }
    }
    obs = part;
  }
  CalibOptions options = SyntheticOptions();
  options.estimate_uncertainty = false;
  CalibSummary summary;
  const StereoRig rig = CalibrateFromObservations(
      options, synthetic.observations, synthetic.truth.image_size, &summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  EXPECT_EQ(summary.pairs_used, 15);
  EXPECT_LT(summary.views[0].points, 54);
  EXPECT_EQ(summary.views[1].points, 54);
  EXPECT_LT(summary.rms_px, 0.2);
  ExpectNearTruth(rig, synthetic.truth);
  // On a 20-wide board ids 0, 21, 42, ... are corners (0, 0), (1, 1),
  // (2, 2) ...: one diagonal line, as a row is; one point off it poses
  // the board; fewer than 8 points never do.
  const std::vector<int> diagonal = {0, 21, 42, 63, 84, 105, 126, 147};
  EXPECT_FALSE(UsablePointIds(diagonal, 20));
  std::vector<int> off = diagonal;
  off.push_back(1);
  EXPECT_TRUE(UsablePointIds(off, 20));
  EXPECT_FALSE(UsablePointIds({0, 1, 2, 3, 4, 5, 6, 7, 8}, 9));
  EXPECT_TRUE(UsablePointIds({0, 1, 2, 3, 4, 5, 6, 7, 9}, 9));
  EXPECT_FALSE(UsablePointIds({0, 1, 2, 9, 10, 11}, 9));
}

TEST(StereoCalibration, SwappedCamerasAreReported) {
  SyntheticRig synthetic = MakeSyntheticViews(10, 0.1, 3);
  for (auto& obs : synthetic.observations) std::swap(obs.left, obs.right);
  const CalibOptions options = SyntheticOptions();
  CalibSummary summary;
  const StereoRig rig = CalibrateFromObservations(
      options, synthetic.observations, synthetic.truth.image_size, &summary);
  EXPECT_GT(rig.right_from_left_translation_mm[0], 0);
  bool warned = false;
  for (const auto& w : summary.warnings)
    warned |= w.find("--swap") != std::string::npos;
  EXPECT_TRUE(warned);
}

CalibSummary CalibrateReal(const std::string& dir,
                           const std::string& left,
                           const std::string& right,
                           const std::string& board,
                           double square_mm,
                           StereoRig* rig) {
  CalibOptions options;
  options.board = ParseBoardSize(board, square_mm);
  options.quiet = true;
  CalibSummary summary;
  *rig = CalibrateStereo(options,
                         LoadImagePairs(dir + "/" + left,
                                        dir + "/" + right,
                                        /*quiet=*/true),
                         &summary);
  return summary;
}

TEST(StereoCalibration, OpenCvSampleSetMeetsTheAcceptanceFigures) {
  STEREOCELL_REQUIRE_DATA(dir, "opencv-stereo-calib");
  StereoRig rig;
  const CalibSummary s =
      CalibrateReal(dir, "left*.jpg", "right*.jpg", "9x6", 1.0, &rig);
  ASSERT_TRUE(s.usable) << s.message;
  RecordProperty("rms_px", std::to_string(s.rms_px));
  RecordProperty("epipolar_px", std::to_string(s.epipolar_px));
  EXPECT_LE(s.rms_px, 0.30);
  EXPECT_LE(s.epipolar_px, 0.15);
  EXPECT_GE(s.pairs_used, 10);
  // The baseline of this rig is about 3.3 squares.
  EXPECT_NEAR(s.baseline_mm, 3.3, 0.3);
  std::cout << CalibSummaryText(s);
}

TEST(StereoCalibration, TopDownRigMeetsTheAcceptanceFigures) {
  STEREOCELL_REQUIRE_DATA(dir, "topdown-box-rig");
  StereoRig rig;
  const CalibSummary s =
      CalibrateReal(dir, "left*.png", "right*.png", "8x5", 15.0, &rig);
  ASSERT_TRUE(s.usable) << s.message;
  EXPECT_LE(s.rms_px, 0.14);
  EXPECT_LE(s.epipolar_px, 0.07);
  EXPECT_NEAR(s.baseline_mm, 60.0, 0.6);
  EXPECT_GE(s.pairs_used, 18);
  std::cout << CalibSummaryText(s);
}

TEST(StereoCalibration, WrongBoardSizeIsNeverUsable) {
  STEREOCELL_REQUIRE_DATA(dir, "opencv-stereo-calib");
  StereoRig rig;
  const CalibSummary s =
      CalibrateReal(dir, "left*.jpg", "right*.jpg", "7x4", 1.0, &rig);
  EXPECT_FALSE(s.usable);
  EXPECT_NE(s.message.find("inner corners"), std::string::npos) << s.message;
}

}  // namespace
}  // namespace stereocell::calib
