// The boards other than chessboards, detected: ChArUco (OpenCV's aruco
// module: markers, then the chessboard corners between them, identified)
// and symmetric and asymmetric circle grids (cv::findCirclesGrid). Used by
// DetectBoardPoints and DetectBoard; see board.h.
#pragma once

#include "stereocell/calib/board.h"

#include <optional>

namespace stereocell::calib {

// cornerSubPix on `corners` with a (2 half + 1)^2 window, half clamped to
// 2-11 px, to 0.001 px or 50 iterations: every board type's refinement.
void RefineCorners(const cv::Mat& gray,
                   double half_px,
                   std::vector<cv::Point2f>* corners);

// A ChArUco board's identified corners (ids ascending, at least
// kMinCharucoCorners, not on one line) or a circle grid's every point.
std::optional<BoardPoints> DetectOtherBoard(const cv::Mat& gray,
                                            const BoardSpec& board);

}  // namespace stereocell::calib
