#include "stereocell/io/middlebury_calib.h"

#include "stereocell/core/error.h"

#include <gtest/gtest.h>

#include "tests/testing/testing.h"
#include <filesystem>

namespace stereocell::io {
namespace {

// Whitespace as irregular as the copies in the wild.
constexpr const char* kIrregular =
    "cam0=[ 999.421 0 294.182 ; 0 999.421 252.932;0 0 1 ]\n"
    "  cam1 =[999.421 0 326.96; 0 999.421 252.932; 0 0 1]\r\n"
    " doffs= 32.778 \n"
    "baseline=193.001\n"
    "width=718\nheight=496\nndisp=73\nisint=0\nvmin=23\nvmax=62\n";

TEST(MiddleburyCalib, ParsesIrregularWhitespace) {
  const MiddleburyCalib calib = ParseMiddleburyCalib(kIrregular, "calib.txt");
  EXPECT_DOUBLE_EQ(calib.cam0(0, 0), 999.421);
  EXPECT_DOUBLE_EQ(calib.cam0(0, 2), 294.182);
  EXPECT_DOUBLE_EQ(calib.cam1(0, 2), 326.96);
  EXPECT_DOUBLE_EQ(calib.doffs_px, 32.778);
  EXPECT_DOUBLE_EQ(calib.baseline_mm, 193.001);
  EXPECT_EQ(calib.width, 718);
  EXPECT_EQ(calib.height, 496);
  EXPECT_EQ(calib.ndisp, 73);
}

// Q of the derived rig reproduces Z = f * B / (d + doffs) and X, Y.
void ExpectQMatchesFormula(const MiddleburyCalib& calib) {
  const StereoRig rig = MiddleburyRig(calib);
  std::string error;
  ASSERT_TRUE(rig.Check(&error)) << error;
  const double f = calib.cam0(0, 0);
  for (double d : {1.0, 17.5, 80.25}) {
    const double x = 100.5, y = 200.25;
    const cv::Vec4d h =
        rig.rectification.disparity_to_depth * cv::Vec4d(x, y, d, 1.0);
    const double z = h[2] / h[3];
    const double expected_z = f * calib.baseline_mm / (d + calib.doffs_px);
    EXPECT_NEAR(z, expected_z, 1e-9 * expected_z);
    EXPECT_NEAR(h[0] / h[3], (x - calib.cam0(0, 2)) * expected_z / f, 1e-6);
    EXPECT_NEAR(h[1] / h[3], (y - calib.cam0(1, 2)) * expected_z / f, 1e-6);
  }
}

TEST(MiddleburyCalib, RigQGivesTheDepthFormula) {
  ExpectQMatchesFormula(ParseMiddleburyCalib(kIrregular, "calib.txt"));
}

TEST(MiddleburyCalib, EveryRealEval3SceneParses) {
  STEREOCELL_REQUIRE_DATA(root, "middlebury/eval3-trainingQ");
  int scenes = 0;
  for (const auto& entry : std::filesystem::directory_iterator(root)) {
    const auto path = entry.path() / "calib.txt";
    if (!std::filesystem::exists(path)) continue;
    const MiddleburyCalib calib = ReadMiddleburyCalib(path.string());
    EXPECT_NEAR(calib.doffs_px, calib.cam1(0, 2) - calib.cam0(0, 2), 2e-3)
        << path;
    EXPECT_GT(calib.ndisp, 0) << path;
    ExpectQMatchesFormula(calib);
    ++scenes;
  }
  EXPECT_EQ(scenes, 9);
}

TEST(MiddleburyCalib, BadTextNamesFileAndKey) {
  try {
    ParseMiddleburyCalib("cam0=[1 0 0; 0 1 0]\n", "x/calib.txt");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("'x/calib.txt': key 'cam0'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ParseMiddleburyCalib("hello\n", "c.txt"), InvalidInput);
  std::string no_baseline = kIrregular;
  no_baseline.replace(no_baseline.find("baseline"), 8, "basel1ne");
  EXPECT_THROW(ParseMiddleburyCalib(no_baseline, "c.txt"), InvalidInput);
  std::string bad_number = kIrregular;
  bad_number.replace(bad_number.find("193.001"), 7, "19x.001");
  EXPECT_THROW(ParseMiddleburyCalib(bad_number, "c.txt"), InvalidInput);
}

}  // namespace
}  // namespace stereocell::io
