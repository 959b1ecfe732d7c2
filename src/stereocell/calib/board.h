// Calibration targets: chessboards (detected with either of OpenCV's two
// detectors, with a guard against the most common user error, a --board
// smaller than the real board), ChArUco boards (identified corners, so a
// partly visible board still counts) and symmetric and asymmetric circle
// grids, as OpenCV's samples and the ROS / MoveIt calibration tools use.
//
// A chessboard is given by its INNER corners (where four squares meet): the
// usual printed 10x7-square board is `9x6`; a ChArUco board by its squares
// (`--board 10x7` is 9x6 corners); a circle grid by its points per row and
// column as OpenCV counts them (an asymmetric grid `4x11`). Board
// coordinates, z = 0: chessboard and ChArUco corner (c, r) and symmetric
// circle (c, r) at (c s, r s), asymmetric circle (c, r) at ((2c + r mod 2)
// s, r s), s = square_mm (a circle grid's spacing). A ChArUco corner's id
// is r * cols + c.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace stereocell::calib {

enum class BoardType { kChessboard, kCharuco, kCircles, kAsymmetricCircles };

// "chessboard", "charuco", "circles", "acircles".
const char* BoardTypeName(BoardType type);
// The inverse; throws InvalidConfiguration naming the choices.
BoardType ParseBoardType(const std::string& text);

struct BoardSpec {
  BoardType type = BoardType::kChessboard;
  int cols = 9;            // points per row (inner corners, circles)
  int rows = 6;            // points per column
  double square_mm = 1.0;  // side of one square; a circle grid's spacing
  // ChArUco only: the markers' side and their ArUco dictionary (OpenCV's
  // name, e.g. DICT_5X5_100).
  double marker_mm = 0;
  std::string dictionary = "DICT_5X5_100";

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

// A board of any type from the command line's words: `size` is COLSxROWS
// of inner corners (chessboard), of squares (ChArUco) or of circles (grids,
// as OpenCV counts them); marker_mm and dictionary for ChArUco only.
BoardSpec MakeBoardSpec(BoardType type,
                        const std::string& size,
                        double square_mm,
                        double marker_mm,
                        const std::string& dictionary);

// "9x6 chessboard", "10x7-square ChArUco (DICT_5X5_100)", "4x11
// asymmetric circle grid": for messages.
std::string BoardDescription(const BoardSpec& board);

// 3D point positions in the board frame (z = 0): every point row-major as
// detected, or those of `ids` in that order.
std::vector<cv::Point3f> BoardCornersInBoard(const BoardSpec& board,
                                             const std::vector<int>& ids = {});

// The printed pattern's extent in the board frame (mm), without margin:
// one spacing beyond the outermost points (a chessboard's or ChArUco's
// outer squares).
cv::Rect2d BoardPatternArea(const BoardSpec& board);

enum class Detector {
  kClassic,      // findChessboardCorners + cornerSubPix
  kSectorBased,  // findChessboardCornersSB, accuracy flags
  kCharuco,      // ArUco markers, then the corners between them
  kCircles,      // findCirclesGrid (symmetric or asymmetric)
};
const char* DetectorName(Detector detector);  // "classic", "sb", ...

// The detectors that can find a board: both chessboard detectors, or the
// one of its type.
std::vector<Detector> DetectorsFor(const BoardSpec& board);

// Points found in one image: all of the board's in order (ids empty), or,
// for ChArUco, those identified, with their ids (ascending).
struct BoardPoints {
  std::vector<cv::Point2f> points;
  std::vector<int> ids;
};

// Fewest identified ChArUco corners a view must show to be used.
inline constexpr int kMinCharucoCorners = 8;

// Whether identified points (ids of a board `cols` points wide) can pose
// the board: at least kMinCharucoCorners of them, not all on one line.
bool UsablePointIds(const std::vector<int>& ids, int cols);

// Finds the board's points, sub-pixel refined, in an 8-bit gray image:
// every point, or for ChArUco at least kMinCharucoCorners of them, not on
// one line. Returns nothing when the board is not found.
std::optional<BoardPoints> DetectBoardPoints(const cv::Mat& gray,
                                             const BoardSpec& board,
                                             Detector detector);

// The whole board's points in order, or nothing (a ChArUco board only when
// every corner is identified).
std::optional<std::vector<cv::Point2f>> DetectBoard(const cv::Mat& gray,
                                                    const BoardSpec& board,
                                                    Detector detector);

// A rendered circle grid's circle radius, in spacings.
inline constexpr double kCircleRadius = 0.3;

// The board as printed, white margin `margin_mm` around its pattern area,
// `px_per_mm` pixels a millimetre, 8-bit gray; x right, y down, the board
// frame's origin at (margin - area.x, margin - area.y) mm from the top
// left. For rendering and printing.
cv::Mat DrawBoard(const BoardSpec& board, double px_per_mm, double margin_mm);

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
