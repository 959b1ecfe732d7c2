// Chessboard targets: the board's geometry, its detection in an image with
// either of OpenCV's two detectors, and a guard against the most common
// user error, a --board that is smaller than the real board.
//
// A board is given by its INNER corners (where four squares meet): the
// usual printed 10x7-square board is `9x6`. Board coordinates: corner (c, r)
// is at (c * square_mm, r * square_mm, 0), c along the longer side as
// OpenCV orders it.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace stereocell::calib {

struct BoardSpec {
  int cols = 9;            // inner corners per row
  int rows = 6;            // inner corners per column
  double square_mm = 1.0;  // side of one square

  cv::Size pattern_size() const { return {cols, rows}; }
  // Index of corner (c, r) in a row-major corner list.
  std::size_t index(int c, int r) const {
    return static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) +
           static_cast<std::size_t>(c);
  }
  int corner_count() const { return cols * rows; }
  bool Check(std::string* error) const;
};

// Parses "9x6" (inner corners, columns x rows). Throws InvalidArgument with
// a message that explains inner corners.
BoardSpec ParseBoardSize(const std::string& text, double square_mm);

// 3D corner positions in the board frame (z = 0), row-major as detected.
std::vector<cv::Point3f> BoardCornersInBoard(const BoardSpec& board);

enum class Detector {
  kClassic,      // findChessboardCorners + cornerSubPix
  kSectorBased,  // findChessboardCornersSB, accuracy flags
};
const char* DetectorName(Detector detector);  // "classic", "sb"

// Finds the board's inner corners, sub-pixel refined, in an 8-bit gray
// image. Returns nothing when the board is not found.
std::optional<std::vector<cv::Point2f>> DetectBoard(const cv::Mat& gray,
                                                    const BoardSpec& board,
                                                    Detector detector);

// How strongly the chessboard pattern continues past the detected corners:
// for each side of the grid, the squares one row beyond the board's border
// squares are sampled; on a real board that is margin or background (score
// ~ 0), on a sub-grid of a larger board it is more chessboard in opposite
// phase (score ~ 1). The score of a side is the smaller of two shares: of
// bright border squares with a dark square beyond, and of dark ones with a
// bright square beyond. Returns the largest over the four sides (samples
// outside the image are skipped; 0 if no side can be measured).
double BoardContinuationScore(const cv::Mat& gray,
                              const BoardSpec& board,
                              const std::vector<cv::Point2f>& corners);

// Score above which a detection is taken for a sub-grid of a larger board.
inline constexpr double kSubGridScore = 0.75;

// Largest second difference of neighbouring corners along rows and
// columns, relative to their spacing: a perspective view of a real board
// stays below ~0.4 even with strong lens distortion (measured: <= 0.21 on
// the OpenCV sample set, <= 0.39 on the top-down rig), while the
// "boards" a detector assembles from unrelated saddle points when --board
// is wrong often reach 0.5-1.8.
double GridIrregularity(const std::vector<cv::Point2f>& corners,
                        const BoardSpec& board);
inline constexpr double kMaxGridIrregularity = 0.5;

// Share of the squares inside the corner grid whose centre is clearly
// bright or dark as the chessboard's parity says (a cell that spans two
// squares, as when a detector skips a row of corners, samples an edge).
double InnerSquareConsistency(const cv::Mat& gray,
                              const BoardSpec& board,
                              const std::vector<cv::Point2f>& corners);
inline constexpr double kMinSquareConsistency = 0.9;

enum class BoardCheck { kOk, kSubGrid, kIrregular };

// Verdict on a detection: a real board of the given size, a sub-grid of a
// larger board, or corners that do not form a regular grid.
BoardCheck CheckDetectedBoard(const cv::Mat& gray,
                              const BoardSpec& board,
                              const std::vector<cv::Point2f>& corners);

}  // namespace stereocell::calib
