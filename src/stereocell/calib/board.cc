#include "stereocell/calib/board.h"

#include "stereocell/calib/board_types.h"
#include "stereocell/core/error.h"
#include "stereocell/core/options.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace stereocell::calib {

bool BoardSpec::Check(std::string* error) const {
  if (cols < 2) {
    return ViolatedConstraint(error, "BoardSpec", "cols", cols, "cols >= 2");
  }
  if (rows < 2) {
    return ViolatedConstraint(error, "BoardSpec", "rows", rows, "rows >= 2");
  }
  if (cols == rows &&
      (type == BoardType::kChessboard || type == BoardType::kCircles)) {
    return ViolatedConstraint(
        error,
        "BoardSpec",
        "rows",
        rows,
        "rows != cols (a square grid of inner corners has no orientation, "
        "so left and right corners cannot be paired reliably)");
  }
  if (!(square_mm > 0) || !(square_mm <= 10000)) {
    return ViolatedConstraint(
        error, "BoardSpec", "square_mm", square_mm, "0 < square_mm <= 10000");
  }
  if (type == BoardType::kCharuco &&
      !(marker_mm > 0 && marker_mm < square_mm)) {
    return ViolatedConstraint(error,
                              "BoardSpec",
                              "marker_mm",
                              marker_mm,
                              "0 < marker_mm < square_mm (the markers sit "
                              "inside the white squares)");
  }
  return true;
}

BoardSpec ParseBoardSize(const std::string& text, double square_mm) {
  BoardSpec board;
  board.square_mm = square_mm;
  char x = 0;
  std::istringstream s(text);
  std::string rest;
  if (!(s >> board.cols >> x >> board.rows) || (x != 'x' && x != 'X') ||
      (s >> rest)) {
    throw InvalidConfiguration(
        "--board '" + text +
        "': expected COLSxROWS of inner corners (where four "
        "squares meet), e.g. 9x6 for a board of 10x7 "
        "squares");
  }
  std::string error;
  if (!board.Check(&error)) throw InvalidConfiguration(error);
  return board;
}

std::vector<cv::Point3f> BoardCornersInBoard(const BoardSpec& board,
                                             const std::vector<int>& ids) {
  auto point = [&](int id) {
    const int c = id % board.cols, r = id / board.cols;
    const double x = board.type == BoardType::kAsymmetricCircles
                         ? (2 * c + r % 2) * board.square_mm
                         : c * board.square_mm;
    return cv::Point3f(
        static_cast<float>(x), static_cast<float>(r * board.square_mm), 0.f);
  };
  std::vector<cv::Point3f> corners;
  if (!ids.empty()) {
    for (int id : ids) corners.push_back(point(id));
    return corners;
  }
  corners.reserve(static_cast<std::size_t>(board.corner_count()));
  for (int id = 0; id < board.corner_count(); ++id) {
    corners.push_back(point(id));
  }
  return corners;
}

cv::Rect2d BoardPatternArea(const BoardSpec& board) {
  const double s = board.square_mm;
  const double width = board.type == BoardType::kAsymmetricCircles
                           ? (2 * board.cols - 1) * s
                           : (board.cols - 1) * s;
  return {-s, -s, width + 2 * s, (board.rows - 1) * s + 2 * s};
}

const char* DetectorName(Detector detector) {
  switch (detector) {
    case Detector::kClassic:
      return "classic";
    case Detector::kSectorBased:
      return "sb";
    case Detector::kCharuco:
      return "charuco";
    case Detector::kCircles:
      return "circles";
  }
  return "?";
}

std::vector<Detector> DetectorsFor(const BoardSpec& board) {
  switch (board.type) {
    case BoardType::kChessboard:
      return {Detector::kClassic, Detector::kSectorBased};
    case BoardType::kCharuco:
      return {Detector::kCharuco};
    default:
      return {Detector::kCircles};
  }
}

namespace {

// Smallest distance between grid neighbours, pixels.
double MinCornerSpacing(const std::vector<cv::Point2f>& corners,
                        const BoardSpec& board) {
  double spacing = 1e9;
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.cols; ++c) {
      const cv::Point2f p = corners[board.index(c, r)];
      if (c + 1 < board.cols) {
        spacing = std::min<double>(
            spacing, cv::norm(p - corners[board.index(c + 1, r)]));
      }
      if (r + 1 < board.rows) {
        spacing = std::min<double>(
            spacing, cv::norm(p - corners[board.index(c, r + 1)]));
      }
    }
  }
  return spacing;
}

}  // namespace

std::optional<BoardPoints> DetectBoardPoints(const cv::Mat& gray,
                                             const BoardSpec& board,
                                             Detector detector) {
  STEREOCELL_CHECK(gray.type() == CV_8UC1)
      << "DetectBoardPoints needs 8-bit gray";
  if (board.type != BoardType::kChessboard) {
    return DetectOtherBoard(gray, board);
  }
  auto corners = DetectBoard(gray, board, detector);
  if (!corners) return std::nullopt;
  return BoardPoints{*corners, {}};
}

std::optional<std::vector<cv::Point2f>> DetectBoard(const cv::Mat& gray,
                                                    const BoardSpec& board,
                                                    Detector detector) {
  STEREOCELL_CHECK(gray.type() == CV_8UC1) << "DetectBoard needs 8-bit gray";
  if (board.type != BoardType::kChessboard) {
    auto found = DetectOtherBoard(gray, board);
    if (!found ||
        found->points.size() != static_cast<std::size_t>(board.corner_count()))
      return std::nullopt;
    return found->points;
  }
  std::vector<cv::Point2f> corners;
  bool found = false;
  if (detector == Detector::kClassic) {
    // The classic detector ran for more than 5 minutes on one 2000 x 1500
    // noise image (OpenCV 4.6); cv::checkChessboard rejects it in 0.1 s,
    // and passes all 66 real board images of both rigs in ../shared/data.
    if (!cv::checkChessboard(gray, board.pattern_size())) return std::nullopt;
    found = cv::findChessboardCorners(
        gray,
        board.pattern_size(),
        corners,
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (found) {
      // An 11x11 half-window (OpenCV's usual choice) unless the squares are
      // so small that it would reach the neighbouring corners.
      RefineCorners(gray, 0.45 * MinCornerSpacing(corners, board), &corners);
    }
  } else {
    found = cv::findChessboardCornersSB(gray,
                                        board.pattern_size(),
                                        corners,
                                        cv::CALIB_CB_ACCURACY |
                                            cv::CALIB_CB_NORMALIZE_IMAGE |
                                            cv::CALIB_CB_EXHAUSTIVE);
  }
  if (!found ||
      corners.size() != static_cast<std::size_t>(board.corner_count())) {
    return std::nullopt;
  }
  return corners;
}

namespace {

// Mean intensity of a small patch around board point (u, v) (in squares),
// or NaN when it falls outside the image.
double SampleSquare(const cv::Mat& gray,
                    const cv::Matx33d& image_from_board,
                    double u,
                    double v,
                    double spread = 0.2) {
  double sum = 0;
  int n = 0;
  for (double du : {-spread, 0.0, spread}) {
    for (double dv : {-spread, 0.0, spread}) {
      const cv::Vec3d p = image_from_board * cv::Vec3d(u + du, v + dv, 1.0);
      if (p[2] <= 0) return NAN;
      const double x = p[0] / p[2], y = p[1] / p[2];
      if (x < 0 || y < 0 || x > gray.cols - 2 || y > gray.rows - 2) {
        return NAN;
      }
      const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
      const double ax = x - x0, ay = y - y0;
      const double v00 = gray.at<uchar>(y0, x0),
                   v01 = gray.at<uchar>(y0, x0 + 1);
      const double v10 = gray.at<uchar>(y0 + 1, x0),
                   v11 = gray.at<uchar>(y0 + 1, x0 + 1);
      sum += (1 - ay) * ((1 - ax) * v00 + ax * v01) +
             ay * ((1 - ax) * v10 + ax * v11);
      ++n;
    }
  }
  return sum / n;
}

// Least-squares homography from board coordinates (corner (c, r) at
// (c, r), in squares) to the image.
std::optional<cv::Matx33d> ImageFromBoard(
    const BoardSpec& board, const std::vector<cv::Point2f>& corners) {
  std::vector<cv::Point2f> grid;
  grid.reserve(corners.size());
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.cols; ++c) grid.emplace_back(c, r);
  }
  const cv::Mat h = cv::findHomography(grid, corners, 0);
  if (h.empty()) return std::nullopt;
  return cv::Matx33d(h);
}

}  // namespace

double BoardContinuationScore(const cv::Mat& gray,
                              const BoardSpec& board,
                              const std::vector<cv::Point2f>& corners) {
  const auto image_from_board = ImageFromBoard(board, corners);
  if (!image_from_board) return 0.0;
  // White and black levels from the squares inside the corner grid.
  std::vector<double> even, odd;
  for (int r = 0; r + 1 < board.rows; ++r) {
    for (int c = 0; c + 1 < board.cols; ++c) {
      const double v = SampleSquare(gray, *image_from_board, c + 0.5, r + 0.5);
      if (!std::isnan(v)) ((r + c) % 2 == 0 ? even : odd).push_back(v);
    }
  }
  if (even.empty() || odd.empty()) return 0.0;
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double mid = (median(even) + median(odd)) / 2;
  // Each side: the line of border squares just outside the corner grid and
  // the line beyond it, walked along the side. On a sub-grid every bright
  // border square has a dark one beyond it and every dark one a bright one;
  // a margin (all bright) or a background (all dark, or unrelated texture)
  // fails one of the two.
  struct Side {
    bool along_x;  // the side runs along x (top/bottom)
    double inner;  // coordinate of the border squares' centres
    double outer;  // coordinate of the squares beyond
  };
  const double cmax = board.cols - 1, rmax = board.rows - 1;
  const Side sides[] = {{true, -0.5, -1.5},
                        {true, rmax + 0.5, rmax + 1.5},
                        {false, -0.5, -1.5},
                        {false, cmax + 0.5, cmax + 1.5}};
  double best = 0.0;
  for (const Side& side : sides) {
    const int n = side.along_x ? board.cols + 1 : board.rows + 1;
    int bright = 0, bright_then_dark = 0, dark = 0, dark_then_bright = 0;
    for (int k = 0; k < n; ++k) {
      const double t = k - 0.5;
      const double inner = SampleSquare(gray,
                                        *image_from_board,
                                        side.along_x ? t : side.inner,
                                        side.along_x ? side.inner : t);
      const double outer = SampleSquare(gray,
                                        *image_from_board,
                                        side.along_x ? t : side.outer,
                                        side.along_x ? side.outer : t);
      if (std::isnan(inner) || std::isnan(outer)) continue;
      if (inner > mid) {
        ++bright;
        bright_then_dark += outer < mid;
      } else {
        ++dark;
        dark_then_bright += outer > mid;
      }
    }
    if (bright < 2 || dark < 2) continue;
    best = std::max(best,
                    std::min(double(bright_then_dark) / bright,
                             double(dark_then_bright) / dark));
  }
  return best;
}

double GridIrregularity(const std::vector<cv::Point2f>& corners,
                        const BoardSpec& board) {
  auto at = [&](int c, int r) { return corners[board.index(c, r)]; };
  double worst = 0;
  auto visit = [&](cv::Point2f a, cv::Point2f b, cv::Point2f c) {
    const double spacing = cv::norm(c - a) / 2;
    if (spacing <= 0) {
      worst = 1e9;
      return;
    }
    worst = std::max(worst, cv::norm(a + c - 2 * b) / spacing);
  };
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 1; c + 1 < board.cols; ++c) {
      visit(at(c - 1, r), at(c, r), at(c + 1, r));
    }
  }
  for (int c = 0; c < board.cols; ++c) {
    for (int r = 1; r + 1 < board.rows; ++r) {
      visit(at(c, r - 1), at(c, r), at(c, r + 1));
    }
  }
  return worst;
}

double InnerSquareConsistency(const cv::Mat& gray,
                              const BoardSpec& board,
                              const std::vector<cv::Point2f>& corners) {
  const auto image_from_board = ImageFromBoard(board, corners);
  if (!image_from_board) return 0.0;
  // Five small patches per cell: the centre and 0.25 cell towards each
  // side. On a real board all five lie in one square; on a lattice that
  // skips corners (cells of 1x3 squares, say) the off-centre ones fall in
  // the neighbouring squares.
  std::vector<double> values[2];
  const double offsets[5][2] = {
      {0, 0}, {-0.25, 0}, {0.25, 0}, {0, -0.25}, {0, 0.25}};
  for (int r = 0; r + 1 < board.rows; ++r) {
    for (int c = 0; c + 1 < board.cols; ++c) {
      for (const auto& o : offsets) {
        values[(r + c) % 2].push_back(SampleSquare(
            gray, *image_from_board, c + 0.5 + o[0], r + 0.5 + o[1], 0.08));
      }
    }
  }
  auto mean = [](const std::vector<double>& v) {
    double sum = 0;
    for (double x : v) sum += x;
    return sum / static_cast<double>(v.size());
  };
  const double m0 = mean(values[0]), m1 = mean(values[1]);
  if (std::isnan(m0) || std::isnan(m1)) return 0.0;
  const double mid = (m0 + m1) / 2, margin = 0.25 * std::abs(m0 - m1);
  if (std::abs(m0 - m1) < 15) return 0.0;  // no black/white contrast
  std::size_t good = 0, total = 0;
  for (int parity = 0; parity < 2; ++parity) {
    const bool bright = (parity == 0) == (m0 > m1);
    for (double v : values[parity]) {
      ++total;
      good += bright ? v > mid + margin : v < mid - margin;
    }
  }
  return static_cast<double>(good) / static_cast<double>(total);
}

BoardCheck CheckDetectedBoard(const cv::Mat& gray,
                              const BoardSpec& board,
                              const std::vector<cv::Point2f>& corners) {
  if (GridIrregularity(corners, board) > kMaxGridIrregularity ||
      InnerSquareConsistency(gray, board, corners) < kMinSquareConsistency) {
    return BoardCheck::kIrregular;
  }
  if (BoardContinuationScore(gray, board, corners) > kSubGridScore) {
    return BoardCheck::kSubGrid;
  }
  return BoardCheck::kOk;
}

}  // namespace stereocell::calib
