#include "stereocell/io/pfm.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"

#include <gtest/gtest.h>

#include "tests/testing/testing.h"
#include <cmath>
#include <cstring>
#include <filesystem>

namespace stereocell::io {
namespace {

TEST(Pfm, RoundTripKeepsValuesNaNAndRowOrder) {
  testing::TempDir dir;
  cv::Mat image(7, 11, CV_32F);
  cv::randu(image, -50, 300);
  image.at<float>(0, 0) = NAN;
  image.at<float>(6, 10) = INFINITY;
  WritePfm(dir / "a.pfm", image);
  const cv::Mat back = ReadPfm(dir / "a.pfm");
  ASSERT_EQ(back.size(), image.size());
  EXPECT_TRUE(std::isnan(back.at<float>(0, 0)));
  EXPECT_TRUE(std::isinf(back.at<float>(6, 10)));
  for (int r = 0; r < 7; ++r)
    for (int c = 0; c < 11; ++c)
      if (r + c != 0 && r + c != 16) {
        ASSERT_EQ(back.at<float>(r, c), image.at<float>(r, c));
      }
  // Bottom-to-top storage: the last bytes hold the first row.
  const std::string bytes = ReadFile(dir / "a.pfm");
  float last_row_first;
  std::memcpy(&last_row_first, bytes.data() + bytes.size() - 11 * 4, 4);
  EXPECT_TRUE(std::isnan(last_row_first));
}

TEST(Pfm, ReadsMiddleburyGroundTruth) {
  STEREOCELL_REQUIRE_DATA(dir, "middlebury/eval3-trainingQ/Teddy");
  const cv::Mat gt = ReadPfm(dir + "/disp0GT.pfm");
  EXPECT_EQ(gt.cols, 450);
  EXPECT_EQ(gt.rows, 375);
  // Teddy's quarter-size disparities lie within calib.txt's ndisp = 64.
  int finite = 0;
  for (int r = 0; r < gt.rows; ++r)
    for (int c = 0; c < gt.cols; ++c) {
      const float d = gt.at<float>(r, c);
      if (std::isfinite(d)) {
        ++finite;
        ASSERT_GE(d, 0);
        ASSERT_LT(d, 64);
      }
    }
  EXPECT_GT(finite, gt.total() * 8 / 10);
}

TEST(Pfm, BadFilesNameTheProblem) {
  testing::TempDir dir;
  WriteFileAtomically(dir / "magic.pfm", "P6\n1 1\n255\nabc");
  EXPECT_THROW(ReadPfm(dir / "magic.pfm"), InvalidInput);
  WriteFileAtomically(dir / "short.pfm", "Pf\n4 4\n-1\n0123");
  try {
    ReadPfm(dir / "short.pfm");
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos);
  }
  WriteFileAtomically(dir / "huge.pfm", "Pf\n30000 30000\n-1\n0123");
  EXPECT_THROW(ReadPfm(dir / "huge.pfm"), InvalidInput);
  WriteFileAtomically(dir / "neg.pfm", "Pf\n-3 4\n-1\n0123");
  EXPECT_THROW(ReadPfm(dir / "neg.pfm"), InvalidInput);
}

}  // namespace
}  // namespace stereocell::io
