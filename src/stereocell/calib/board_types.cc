#include "stereocell/calib/board_types.h"

#include "stereocell/core/error.h"

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <utility>

namespace stereocell::calib {
namespace {

const std::pair<const char*, int> kDictionaries[] = {
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
    {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250},
    {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
    {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250},
    {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
    {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
    {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50},
    {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
    {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
};

std::optional<int> DictionaryId(const std::string& name) {
  for (const auto& [n, id] : kDictionaries) {
    if (name == n) return id;
  }
  return std::nullopt;
}

// OpenCV's ChArUco board of `board`: squares = inner corners + 1.
cv::Ptr<cv::aruco::CharucoBoard> Charuco(const BoardSpec& board) {
  const auto id = DictionaryId(board.dictionary);
  STEREOCELL_CHECK(id.has_value()) << "unknown dictionary " << board.dictionary;
  return cv::aruco::CharucoBoard::create(
      board.cols + 1,
      board.rows + 1,
      static_cast<float>(board.square_mm),
      static_cast<float>(board.marker_mm),
      cv::aruco::getPredefinedDictionary(*id));
}

}  // namespace

bool UsablePointIds(const std::vector<int>& ids, int cols) {
  if (static_cast<int>(ids.size()) < kMinCharucoCorners) return false;
  // Not all on one line (a row, a column or a diagonal): some point off
  // the line through the first two.
  const cv::Point p0(ids[0] % cols, ids[0] / cols);
  const cv::Point d(ids[1] % cols - p0.x, ids[1] / cols - p0.y);
  for (std::size_t i = 2; i < ids.size(); ++i) {
    const cv::Point e(ids[i] % cols - p0.x, ids[i] / cols - p0.y);
    if (d.x * e.y - d.y * e.x != 0) return true;
  }
  return false;
}

const char* BoardTypeName(BoardType type) {
  switch (type) {
    case BoardType::kChessboard:
      return "chessboard";
    case BoardType::kCharuco:
      return "charuco";
    case BoardType::kCircles:
      return "circles";
    case BoardType::kAsymmetricCircles:
      return "acircles";
  }
  return "?";
}

BoardType ParseBoardType(const std::string& text) {
  for (BoardType t : {BoardType::kChessboard,
                      BoardType::kCharuco,
                      BoardType::kCircles,
                      BoardType::kAsymmetricCircles}) {
    if (text == BoardTypeName(t)) return t;
  }
  throw InvalidConfiguration("--board-type '" + text +
                             "': expected chessboard, charuco, circles or "
                             "acircles");
}

BoardSpec MakeBoardSpec(BoardType type,
                        const std::string& size,
                        double square_mm,
                        double marker_mm,
                        const std::string& dictionary) {
  if (type == BoardType::kChessboard) return ParseBoardSize(size, square_mm);
  BoardSpec board;
  board.type = type;
  board.square_mm = square_mm;
  board.marker_mm = marker_mm;
  board.dictionary = dictionary;
  char x = 0;
  std::istringstream s(size);
  std::string rest;
  int cols = 0, rows = 0;
  if (!(s >> cols >> x >> rows) || (x != 'x' && x != 'X') || (s >> rest)) {
    throw InvalidConfiguration(
        "--board '" + size + "': expected COLSxROWS of " +
        (type == BoardType::kCharuco
             ? std::string("squares, e.g. 10x7 for a ChArUco board of 10x7 "
                           "squares")
             : std::string("circles as OpenCV counts them (points per row x "
                           "per column), e.g. 4x11 for OpenCV's asymmetric "
                           "grid")));
  }
  if (type == BoardType::kCharuco) {
    if (!DictionaryId(dictionary)) {
      std::string names;
      for (const auto& [n, id] : kDictionaries) names += std::string(" ") + n;
      throw InvalidConfiguration("--dictionary '" + dictionary +
                                 "': not an ArUco dictionary; one of" + names);
    }
    if (cols < 3 || rows < 3) {
      throw InvalidConfiguration(
          "--board '" + size +
          "': a ChArUco board needs at least 3x3 squares (it counts "
          "squares, not corners)");
    }
    cols -= 1;  // inner corners
    rows -= 1;
    if (cols * rows < kMinCharucoCorners) {
      throw InvalidConfiguration(
          "--board '" + size + "': a ChArUco board of " +
          std::to_string(cols * rows) +
          " inner corners; a view needs at "
          "least " +
          std::to_string(kMinCharucoCorners) +
          " identified corners, so at least 4x4 squares");
    }
    if (!(marker_mm > 0)) {
      throw InvalidConfiguration(
          "--marker-mm is required for a ChArUco board: the side of its "
          "markers (inside the white squares, smaller than --square-mm)");
    }
  }
  board.cols = cols;
  board.rows = rows;
  std::string error;
  if (!board.Check(&error)) throw InvalidConfiguration(error);
  const int markers = (board.cols + 1) * (board.rows + 1) / 2;
  if (type == BoardType::kCharuco) {
    const int available =
        cv::aruco::getPredefinedDictionary(*DictionaryId(dictionary))
            ->bytesList.rows;
    if (markers > available) {
      throw InvalidConfiguration(
          "--board '" + size + "' needs " + std::to_string(markers) +
          " markers but " + dictionary + " has " + std::to_string(available));
    }
  }
  return board;
}

std::string BoardDescription(const BoardSpec& board) {
  std::string size =
      std::to_string(board.cols) + "x" + std::to_string(board.rows);
  switch (board.type) {
    case BoardType::kChessboard:
      return size + " chessboard";
    case BoardType::kCharuco:
      return std::to_string(board.cols + 1) + "x" +
             std::to_string(board.rows + 1) + "-square ChArUco board (" +
             board.dictionary + ")";
    case BoardType::kCircles:
      return size + " circle grid";
    case BoardType::kAsymmetricCircles:
      return size + " asymmetric circle grid";
  }
  return size;
}

void RefineCorners(const cv::Mat& gray,
                   double half_px,
                   std::vector<cv::Point2f>* corners) {
  const int half = std::clamp(static_cast<int>(half_px), 2, 11);
  cv::cornerSubPix(
      gray,
      *corners,
      cv::Size(half, half),
      cv::Size(-1, -1),
      cv::TermCriteria(
          cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 0.001));
}

std::optional<BoardPoints> DetectOtherBoard(const cv::Mat& gray,
                                            const BoardSpec& board) {
  STEREOCELL_CHECK(gray.type() == CV_8UC1);
  BoardPoints out;
  if (board.type == BoardType::kCharuco) {
    const auto charuco = Charuco(board);
    std::vector<std::vector<cv::Point2f>> marker_corners;
    std::vector<int> marker_ids;
    cv::aruco::detectMarkers(gray,
                             charuco->dictionary,
                             marker_corners,
                             marker_ids,
                             cv::aruco::DetectorParameters::create());
    if (marker_ids.size() < 2) return std::nullopt;
    std::vector<cv::Point2f> corners;
    std::vector<int> ids;
    cv::aruco::interpolateCornersCharuco(
        marker_corners, marker_ids, gray, charuco, corners, ids);
    if (corners.empty()) return std::nullopt;
    // Refined again as the chessboard's corners are: OpenCV 4.6's ChArUco
    // corners stand (+0.5, +0.5) px off where the board is (measured on
    // rendered boards against the true projection, every view alike; the
    // circle grids' and chessboards' do not). The window stays inside the
    // white margin between a corner and the markers next to it.
    double marker_px = 0;
    for (const auto& m : marker_corners) {
      marker_px += 0.25 * (cv::norm(m[1] - m[0]) + cv::norm(m[2] - m[1]) +
                           cv::norm(m[3] - m[2]) + cv::norm(m[0] - m[3]));
    }
    marker_px /= static_cast<double>(marker_corners.size());
    const double margin_px =
        0.5 * (board.square_mm - board.marker_mm) * marker_px / board.marker_mm;
    RefineCorners(gray, 0.8 * margin_px, &corners);
    // Ascending ids, so that both views of a pair intersect simply.
    std::vector<std::size_t> order(ids.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return ids[a] < ids[b];
    });
    for (std::size_t i : order) {
      out.points.push_back(corners[i]);
      out.ids.push_back(ids[i]);
    }
    if (!UsablePointIds(out.ids, board.cols)) return std::nullopt;
    // Every corner found: the board in order, like the other types.
    if (static_cast<int>(out.ids.size()) == board.corner_count()) {
      out.ids.clear();
    }
    return out;
  }
  const int flags = board.type == BoardType::kAsymmetricCircles
                        ? cv::CALIB_CB_ASYMMETRIC_GRID
                        : cv::CALIB_CB_SYMMETRIC_GRID;
  // Circles are dark blobs on white; OpenCV's blob detector's default
  // area limits (25-5000 px) would miss a near board's circles.
  cv::SimpleBlobDetector::Params params;
  params.minArea = 10;
  params.maxArea = 0.05f * static_cast<float>(gray.total());
  const auto blobs = cv::SimpleBlobDetector::create(params);
  // OpenCV's grid finder first; where it gives up (a symmetric grid turned
  // by about 90 degrees in the image, strong perspective), its clustering
  // variant: on the rendered grids of the tests it finds the 5 of 12
  // symmetric views the first missed.
  for (const int extra : {0, static_cast<int>(cv::CALIB_CB_CLUSTERING)}) {
    // The clustering is quadratic in the blobs: not on a cluttered image
    // (a frame without the board, in capture).
    if (extra != 0) {
      std::vector<cv::KeyPoint> found;
      blobs->detect(gray, found);
      if (found.size() > 4 * static_cast<std::size_t>(board.corner_count())) {
        break;
      }
    }
    out.points.clear();
    if (cv::findCirclesGrid(
            gray, board.pattern_size(), out.points, flags | extra, blobs) &&
        out.points.size() == static_cast<std::size_t>(board.corner_count())) {
      return out;
    }
  }
  return std::nullopt;
}

cv::Mat DrawBoard(const BoardSpec& board, double px_per_mm, double margin_mm) {
  const cv::Rect2d area = BoardPatternArea(board);
  const int margin = static_cast<int>(std::lround(margin_mm * px_per_mm));
  const int width = static_cast<int>(std::lround(area.width * px_per_mm));
  const int height = static_cast<int>(std::lround(area.height * px_per_mm));
  cv::Mat page(height + 2 * margin, width + 2 * margin, CV_8U, cv::Scalar(255));
  const cv::Mat pattern = page(cv::Rect(margin, margin, width, height));
  const double s = board.square_mm * px_per_mm;
  if (board.type == BoardType::kCharuco) {
    // OpenCV's own drawing. Its board frame's y runs up the drawing, so
    // corner k = (c, r) is at (c s, r s) of board.h's frame turned half
    // about the x axis: the same rigid board, its z into the paper.
    cv::Mat drawn;
    Charuco(board)->draw(pattern.size(), drawn, 0, 1);
    drawn.copyTo(pattern);
  } else if (board.type == BoardType::kChessboard) {
    for (int r = -1; r < board.rows; ++r) {
      for (int c = -1; c < board.cols; ++c) {
        if ((c + r) % 2 != 0) continue;
        cv::rectangle(pattern,
                      cv::Rect(static_cast<int>(std::lround((c + 1) * s)),
                               static_cast<int>(std::lround((r + 1) * s)),
                               static_cast<int>(std::lround(s)),
                               static_cast<int>(std::lround(s))),
                      cv::Scalar(0),
                      cv::FILLED);
      }
    }
  } else {
    for (const cv::Point3f& p : BoardCornersInBoard(board)) {
      const cv::Point2d centre((p.x - area.x) * px_per_mm,
                               (p.y - area.y) * px_per_mm);
      cv::circle(pattern,
                 cv::Point(static_cast<int>(std::lround(centre.x * 16)),
                           static_cast<int>(std::lround(centre.y * 16))),
                 static_cast<int>(std::lround(kCircleRadius * s * 16)),
                 cv::Scalar(0),
                 cv::FILLED,
                 cv::LINE_AA,
                 4);
    }
  }
  return page;
}

}  // namespace stereocell::calib
