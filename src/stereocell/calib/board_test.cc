#include "stereocell/calib/board.h"

#include "stereocell/core/error.h"
#include "stereocell/io/image_io.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "tests/testing/testing.h"
#include <filesystem>

namespace stereocell::calib {
namespace {

// A board of (cols+1) x (rows+1) squares with a white margin, warped into a
// 640x480 image by a mild perspective; returns the true inner corners.
cv::Mat RenderBoard(int cols, int rows, std::vector<cv::Point2f>* corners) {
  constexpr int kSquare = 40, kMargin = 40;
  const int w = (cols + 1) * kSquare + 2 * kMargin;
  const int h = (rows + 1) * kSquare + 2 * kMargin;
  // Draw at 4x and area-average down, so edges are anti-aliased.
  cv::Mat flat(h * 4, w * 4, CV_8U, cv::Scalar(235));
  for (int r = 0; r <= rows; ++r) {
    for (int c = 0; c <= cols; ++c) {
      if ((r + c) % 2 == 0) {
        cv::rectangle(flat,
                      cv::Rect((kMargin + c * kSquare) * 4,
                               (kMargin + r * kSquare) * 4,
                               kSquare * 4,
                               kSquare * 4),
                      cv::Scalar(20),
                      cv::FILLED);
      }
    }
  }
  cv::resize(flat, flat, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  const std::vector<cv::Point2f> src = {
      {0, 0}, {float(w), 0}, {float(w), float(h)}, {0, float(h)}};
  const std::vector<cv::Point2f> dst = {
      {70, 50}, {590, 80}, {560, 440}, {90, 420}};
  const cv::Mat homography = cv::getPerspectiveTransform(src, dst);
  cv::Mat image;
  cv::warpPerspective(flat,
                      image,
                      homography,
                      cv::Size(640, 480),
                      cv::INTER_CUBIC,
                      cv::BORDER_CONSTANT,
                      cv::Scalar(128));
  std::vector<cv::Point2f> truth;
  for (int r = 1; r <= rows; ++r) {
    for (int c = 1; c <= cols; ++c) {
      // Pixel centres: the corner at flat position p lies at p - 0.5 in
      // pixel-centre coordinates of the downsampled image.
      truth.emplace_back(kMargin + c * kSquare - 0.5f,
                         kMargin + r * kSquare - 0.5f);
    }
  }
  cv::perspectiveTransform(truth, *corners, homography);
  return image;
}

TEST(Board, ParseBoardSizeExplainsInnerCorners) {
  const BoardSpec board = ParseBoardSize("9x6", 25.0);
  EXPECT_EQ(board.cols, 9);
  EXPECT_EQ(board.rows, 6);
  EXPECT_EQ(board.corner_count(), 54);
  for (const char* bad : {"9", "9x", "x6", "9*6", "9x6x2", "1x6"}) {
    try {
      ParseBoardSize(bad, 1.0);
      ADD_FAILURE() << bad;
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(bad[0] == '1' ? "cols" : "inner"),
                std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW(ParseBoardSize("6x6", 1.0), InvalidArgument);
  EXPECT_THROW(ParseBoardSize("9x6", 0.0), InvalidArgument);
}

TEST(Board, BothDetectorsFindRenderedCornersToASubPixel) {
  std::vector<cv::Point2f> truth;
  const cv::Mat image = RenderBoard(9, 6, &truth);
  const BoardSpec board = ParseBoardSize("9x6", 1.0);
  for (Detector detector : {Detector::kClassic, Detector::kSectorBased}) {
    const auto corners = DetectBoard(image, board, detector);
    ASSERT_TRUE(corners) << DetectorName(detector);
    std::vector<cv::Point2f> found = *corners;
    if (cv::norm(found.front() - truth.front()) >
        cv::norm(found.back() - truth.front())) {
      std::reverse(found.begin(), found.end());
    }
    double worst = 0, sum = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const double e = cv::norm(found[i] - truth[i]);
      worst = std::max(worst, e);
      sum += e;
    }
    EXPECT_LT(sum / truth.size(), 0.1) << DetectorName(detector);
    EXPECT_LT(worst, 0.3) << DetectorName(detector);
    EXPECT_LT(BoardContinuationScore(image, board, found), kSubGridScore);
  }
}

TEST(Board, SubGridOfALargerBoardIsRecognised) {
  std::vector<cv::Point2f> truth;
  const cv::Mat image = RenderBoard(9, 6, &truth);
  // Every 7x4 window of the true 9x6 corners is a sub-grid.
  const BoardSpec small = ParseBoardSize("7x4", 1.0);
  for (int r0 = 0; r0 <= 2; ++r0) {
    for (int c0 = 0; c0 <= 2; ++c0) {
      std::vector<cv::Point2f> window;
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 7; ++c) {
          window.push_back(
              truth[static_cast<std::size_t>((r0 + r) * 9 + c0 + c)]);
        }
      }
      EXPECT_GT(BoardContinuationScore(image, small, window), kSubGridScore)
          << c0 << "," << r0;
      EXPECT_EQ(CheckDetectedBoard(image, small, window), BoardCheck::kSubGrid);
    }
  }
  const BoardSpec full = ParseBoardSize("9x6", 1.0);
  EXPECT_LT(BoardContinuationScore(image, full, truth), 0.2);
  EXPECT_EQ(CheckDetectedBoard(image, full, truth), BoardCheck::kOk);
}

TEST(Board, IrregularCornersAreNotABoard) {
  std::vector<cv::Point2f> truth;
  const cv::Mat image = RenderBoard(9, 6, &truth);
  const BoardSpec full = ParseBoardSize("9x6", 1.0);
  EXPECT_LT(GridIrregularity(truth, full), 0.05);
  std::vector<cv::Point2f> moved = truth;
  std::swap(moved[10], moved[30]);
  EXPECT_GT(GridIrregularity(moved, full), kMaxGridIrregularity);
  EXPECT_EQ(CheckDetectedBoard(image, full, moved), BoardCheck::kIrregular);
}

TEST(Board, RealBoardsPassAndWrongSizesAreRejected) {
  STEREOCELL_REQUIRE_DATA(dir, "opencv-stereo-calib");
  const BoardSpec right_size = ParseBoardSize("9x6", 1.0);
  const BoardSpec wrong_size = ParseBoardSize("7x4", 1.0);
  int checked = 0, wrong_found = 0, wrong_rejected = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".jpg") continue;
    const cv::Mat gray =
        io::ReadImage(entry.path().string(), io::ImageMode::kGray);
    for (Detector detector : {Detector::kClassic, Detector::kSectorBased}) {
      if (const auto c = DetectBoard(gray, right_size, detector)) {
        ++checked;
        EXPECT_EQ(CheckDetectedBoard(gray, right_size, *c), BoardCheck::kOk)
            << entry.path() << " " << DetectorName(detector);
      }
      if (const auto c = DetectBoard(gray, wrong_size, detector)) {
        ++wrong_found;
        const bool rejected =
            CheckDetectedBoard(gray, wrong_size, *c) != BoardCheck::kOk;
        wrong_rejected += rejected;
      }
    }
  }
  EXPECT_GE(checked, 40);
  RecordProperty("wrong_size_found", wrong_found);
  RecordProperty("wrong_size_rejected", wrong_rejected);
  // Measured: every 7x4 "board" found on this 9x6 set is rejected.
  EXPECT_GT(wrong_found, 0);
  EXPECT_EQ(wrong_rejected, wrong_found);
}

}  // namespace
}  // namespace stereocell::calib
