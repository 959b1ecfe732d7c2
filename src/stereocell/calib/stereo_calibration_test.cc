#include "stereocell/calib/stereo_calibration.h"

#include "stereocell/calib/calib_report.h"
#include "stereocell/calib/image_pairs.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "tests/testing/testing.h"
#include <filesystem>
#include <random>

namespace stereocell::calib {
namespace {

struct SyntheticRig {
  StereoRig truth;
  std::vector<StereoObservation> observations;
};

// Projects a 9x6 board (25 mm squares) at random poses 400-900 mm in front
// of a known rig through its distortion, with Gaussian corner noise.
SyntheticRig MakeSyntheticViews(int views, double noise_px, unsigned seed) {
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
    cv::Matx33d r2 = rig.right_from_left_rotation * board_rot;
    cv::Vec3d t2 = rig.right_from_left_rotation * tvec +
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

TEST(StereoCalibration, RecoversAKnownRigFromNoisySyntheticCorners) {
  const SyntheticRig synthetic = MakeSyntheticViews(15, 0.1, 7);
  const CalibOptions options = SyntheticOptions();
  CalibSummary summary;
  const StereoRig rig = CalibrateFromObservations(
      options, synthetic.observations, synthetic.truth.image_size, &summary);
  ASSERT_TRUE(summary.usable) << summary.message;
  const StereoRig& truth = synthetic.truth;
  EXPECT_NEAR(rig.left.fx(), truth.left.fx(), 0.005 * truth.left.fx());
  EXPECT_NEAR(rig.right.fy(), truth.right.fy(), 0.005 * truth.right.fy());
  EXPECT_NEAR(
      rig.baseline_mm(), truth.baseline_mm(), 0.005 * truth.baseline_mm());
  EXPECT_NEAR(rig.left.cx(), truth.left.cx(), 2.0);
  EXPECT_NEAR(rig.left.cy(), truth.left.cy(), 2.0);
  EXPECT_NEAR(rig.right.cx(), truth.right.cx(), 2.0);
  EXPECT_NEAR(rig.right.cy(), truth.right.cy(), 2.0);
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
