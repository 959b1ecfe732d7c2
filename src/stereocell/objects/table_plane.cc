#include "stereocell/objects/table_plane.h"

#include "stereocell/calib/board.h"
#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/io/file_util.h"

#include <opencv2/core/persistence.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace stereocell::objects {

bool TablePlaneOptions::Check(std::string* error) const {
  if (!(min_distance_mm > 0 && max_distance_mm > min_distance_mm)) {
    return ViolatedConstraint(error,
                              "TablePlaneOptions",
                              "max_distance_mm",
                              max_distance_mm,
                              "0 < min_distance_mm < max_distance_mm");
  }
  if (!(max_tilt_deg > 0 && max_tilt_deg < 90)) {
    return ViolatedConstraint(error,
                              "TablePlaneOptions",
                              "max_tilt_deg",
                              max_tilt_deg,
                              "0 < max_tilt_deg < 90");
  }
  return true;
}

namespace {

double DepthSlope(const StereoRig& rig, double depth_mm) {
  // Z = f B / (d + doffs): |dZ/dd| = Z^2 / (f B).
  const double fb = rig.rectification.f_px() * rig.rectification.baseline_mm();
  return depth_mm * depth_mm / fb;
}

}  // namespace

cloud::Plane PlaneOfDisparity(const stereo::DisparityPlane& p,
                              const StereoRig& rig) {
  STEREOCELL_CHECK(rig.has_rectification);
  const double w = rig.image_size.width - 1, h = rig.image_size.height - 1;
  const cv::Point2d corners[4] = {{0, 0}, {w, 0}, {0, h}, {w, h}};
  cv::Vec3d pts[4];
  for (int i = 0; i < 4; ++i) {
    const double d = p.At(corners[i].x, corners[i].y);
    const cv::Vec4d hq = rig.rectification.disparity_to_depth *
                         cv::Vec4d(corners[i].x, corners[i].y, d, 1);
    if (!(hq[3] > 0)) {
      throw InvalidInput(
          "the plane found is not in front of both cameras (its disparity "
          "at an image corner is at or below zero)");
    }
    pts[i] = {hq[0] / hq[3], hq[1] / hq[3], hq[2] / hq[3]};
  }
  cv::Vec3d n = (pts[1] - pts[0]).cross(pts[2] - pts[0]);
  n /= cv::norm(n);
  cloud::Plane plane;
  plane.normal = n;
  plane.offset_mm = -n.dot(pts[0]);
  if (plane.offset_mm < 0) {
    plane.normal = -plane.normal;
    plane.offset_mm = -plane.offset_mm;
  }
  return plane;
}

stereo::DisparityPlane DisparityOfPlane(const cloud::Plane& plane,
                                        const StereoRig& rig) {
  STEREOCELL_CHECK(rig.has_rectification);
  const cv::Matx44d& q = rig.rectification.disparity_to_depth;
  // n . X(d) + offset = 0 with X(d) = (Q v)_xyz / (Q v)_w, v = (x, y, d, 1):
  // linear in d.
  auto disparity_at = [&](double x, double y) {
    double k0 = 0, k1 = 0;  // (n, offset) . (Q v) = k0 + k1 d
    for (int r = 0; r < 4; ++r) {
      const double weight = r < 3 ? plane.normal[r] : plane.offset_mm;
      k0 += weight * (q(r, 0) * x + q(r, 1) * y + q(r, 3));
      k1 += weight * q(r, 2);
    }
    return -k0 / k1;
  };
  const double w = rig.image_size.width - 1, h = rig.image_size.height - 1;
  const double d00 = disparity_at(0, 0), d10 = disparity_at(w, 0),
               d01 = disparity_at(0, h);
  return {(d10 - d00) / w, (d01 - d00) / h, d00};
}

double PlaneDepthAt(const cloud::Plane& plane,
                    const StereoRig& rig,
                    double x,
                    double y) {
  const cv::Matx44d& q = rig.rectification.disparity_to_depth;
  // The ray through the pixel: (x - cx, y - cy, f).
  const cv::Vec3d ray(x + q(0, 3), y + q(1, 3), q(2, 3));
  const double t = -plane.offset_mm / plane.normal.dot(ray);
  return t * ray[2];
}

double PlaneTiltDeg(const cloud::Plane& plane) {
  return std::acos(std::min(1.0, std::abs(plane.normal[2]))) * 180 / M_PI;
}

TablePlane DescribeTablePlane(const cloud::Plane& plane,
                              const StereoRig& rig,
                              const std::string& method) {
  TablePlane t;
  t.plane = plane;
  t.method = method;
  t.disparity = DisparityOfPlane(plane, rig);
  t.distance_mm = PlaneDepthAt(plane,
                               rig,
                               (rig.image_size.width - 1) / 2.0,
                               (rig.image_size.height - 1) / 2.0);
  t.tilt_deg = PlaneTiltDeg(plane);
  return t;
}

bool PlausibleTable(const TablePlane& t,
                    const TablePlaneOptions& options,
                    std::string* why) {
  char text[320];
  if (!(t.distance_mm >= options.min_distance_mm &&
        t.distance_mm <= options.max_distance_mm)) {
    std::snprintf(text,
                  sizeof text,
                  "the plane found lies %.0f mm away, outside the working "
                  "range %.0f to %.0f mm",
                  t.distance_mm,
                  options.min_distance_mm,
                  options.max_distance_mm);
    if (why != nullptr) *why = text;
    return false;
  }
  if (t.tilt_deg > options.max_tilt_deg) {
    std::snprintf(text,
                  sizeof text,
                  "the plane found is tilted %.0f deg from the optical axis "
                  "(a table faces the cameras: at most %.0f)",
                  t.tilt_deg,
                  options.max_tilt_deg);
    if (why != nullptr) *why = text;
    return false;
  }
  return true;
}

namespace {

// The disparity plane options of `options` for `rig`: the search range
// from the working range.
stereo::DisparityPlaneOptions PlaneFitOptions(const StereoRig& rig,
                                              const TablePlaneOptions& options,
                                              int width,
                                              const std::string& name) {
  CheckOptionsOrThrow(options);
  STEREOCELL_CHECK(rig.has_rectification);
  const double fb = rig.rectification.f_px() * rig.rectification.baseline_mm();
  const double doffs = rig.rectification.doffs_px();
  stereo::DisparityPlaneOptions fit = options.fit;
  fit.min_disparity = std::max(0.0, fb / options.max_distance_mm - doffs);
  fit.max_disparity =
      std::min(fb / options.min_distance_mm - doffs, 0.9 * width);
  if (!(fit.max_disparity > fit.min_disparity + 1)) {
    throw InvalidConfiguration(
        "a table " + std::to_string(options.min_distance_mm) + " to " +
        std::to_string(options.max_distance_mm) +
        " mm away has no disparity inside '" + name + "' for this rig");
  }
  return fit;
}

// The table of a disparity plane fit (method "pair"); InvalidInput naming
// `name` when it cannot be a work table.
TablePlane TableOfFit(const stereo::DisparityPlaneFit& f,
                      const StereoRig& rig,
                      const TablePlaneOptions& options,
                      const std::string& name) {
  TablePlane t =
      DescribeTablePlane(PlaneOfDisparity(f.plane, rig), rig, "pair");
  t.disparity = f.plane;
  t.support = f.support;
  const double slope = DepthSlope(rig, t.distance_mm);
  t.distance_sd_mm = slope * f.centre_sd_px;
  t.halves_spread_mm = slope * f.halves_spread_px;
  std::string why;
  if (!PlausibleTable(t, options, &why)) {
    throw InvalidInput("'" + name + "': " + why);
  }
  return t;
}

}  // namespace

TablePlane FitTablePlaneOfPair(const cv::Mat& left,
                               const cv::Mat& right,
                               const StereoRig& rig,
                               const TablePlaneOptions& options,
                               const std::string& name) {
  const stereo::DisparityPlaneOptions fit =
      PlaneFitOptions(rig, options, left.cols, name);
  stereo::DisparityPlaneFit f;
  try {
    f = stereo::FitDisparityPlane(left, right, fit);
  } catch (const NotConverged& e) {
    throw NotConverged("'" + name + "': no table plane in the pair (" +
                       e.what() + ")");
  }
  return TableOfFit(f, rig, options, name);
}

TablePlane RefineTablePlaneOfPair(const cv::Mat& left,
                                  const cv::Mat& right,
                                  const StereoRig& rig,
                                  const TablePlaneOptions& options,
                                  const TablePlane& start,
                                  const std::string& name,
                                  bool uncertainty) {
  const stereo::DisparityPlaneOptions fit =
      PlaneFitOptions(rig, options, left.cols, name);
  stereo::DisparityPlaneFit f;
  try {
    f = stereo::RefineDisparityPlane(
        left, right, start.disparity, fit, uncertainty);
  } catch (const NotConverged& e) {
    throw NotConverged("'" + name + "': the table plane lost (" + e.what() +
                       ")");
  }
  return TableOfFit(f, rig, options, name);
}

double TablePlanesApartMm(const TablePlane& a,
                          const TablePlane& b,
                          const StereoRig& rig) {
  const double w = rig.image_size.width - 1, h = rig.image_size.height - 1;
  double apart = 0;
  for (const cv::Point2d c : {cv::Point2d(0, 0),
                              cv::Point2d(w, 0),
                              cv::Point2d(0, h),
                              cv::Point2d(w, h),
                              cv::Point2d(w / 2, h / 2)}) {
    apart = std::max(apart,
                     std::abs(PlaneDepthAt(a.plane, rig, c.x, c.y) -
                              PlaneDepthAt(b.plane, rig, c.x, c.y)));
  }
  return apart;
}

nlohmann::json TablePlaneJson(const TablePlane& t) {
  return {{"method", t.method},
          {"normal", {t.plane.normal[0], t.plane.normal[1], t.plane.normal[2]}},
          {"offset_mm", t.plane.offset_mm},
          {"distance_mm", t.distance_mm},
          {"distance_sd_mm", t.distance_sd_mm},
          {"halves_spread_mm", t.halves_spread_mm},
          {"tilt_deg", t.tilt_deg},
          {"support", t.support},
          {"disparity",
           {{"a", t.disparity.a}, {"b", t.disparity.b}, {"c", t.disparity.c}}}};
}

}  // namespace stereocell::objects

namespace stereocell::objects {

RegisteredTable RegisterTable(const cv::Mat& left,
                              const cv::Mat& right,
                              const StereoRig& rig,
                              const calib::BoardSpec& board,
                              const std::string& name) {
  STEREOCELL_CHECK(rig.has_rectification);
  const int cols = board.cols, rows = board.rows;
  const double square_mm = board.square_mm;
  auto grey = [](const cv::Mat& image) {
    cv::Mat g;
    if (image.channels() == 3) {
      cv::cvtColor(image, g, cv::COLOR_BGR2GRAY);
    } else {
      g = image;
    }
    return g;
  };
  const cv::Mat lg = grey(left), rg = grey(right);
  std::optional<std::vector<cv::Point2f>> lc, rc;
  for (const calib::Detector d : calib::DetectorsFor(board)) {
    if (!lc) lc = calib::DetectBoard(lg, board, d);
    if (!rc) rc = calib::DetectBoard(rg, board, d);
  }
  if (!lc || !rc) {
    throw InvalidInput("'" + name + "': no " + calib::BoardDescription(board) +
                       " found in " + (!lc ? "the left" : "the right") +
                       " image (the board must lie flat on the table, "
                       "wholly in both views)");
  }
  // The same corner in both views: rows agree after rectification, and the
  // detectors may number a board from either end.
  std::vector<cv::Point2f> r = *rc;
  const auto row_error = [&](const std::vector<cv::Point2f>& cand) {
    double e = 0;
    for (std::size_t i = 0; i < cand.size(); ++i) {
      e += std::abs(cand[i].y - (*lc)[i].y);
    }
    return e / cand.size();
  };
  // A chessboard's or symmetric grid's numbering may run from either end;
  // a ChArUco board's and an asymmetric grid's is the board's own.
  // (An asymmetric grid with an even number of rows looks the same turned
  // half round.)
  const bool symmetric = board.type == calib::BoardType::kChessboard ||
                         board.type == calib::BoardType::kCircles ||
                         (board.type == calib::BoardType::kAsymmetricCircles &&
                          board.rows % 2 == 0);
  std::vector<cv::Point2f> reversed(r.rbegin(), r.rend());
  if (symmetric && row_error(reversed) < row_error(r)) r = reversed;
  // One numbering whichever the detector chose: corner 0 is the end of the
  // board nearer the left image's top-left corner.
  std::vector<cv::Point2f>& l = *lc;
  if (symmetric && l.back().x + l.back().y < l.front().x + l.front().y) {
    std::reverse(l.begin(), l.end());
    std::reverse(r.begin(), r.end());
  }
  std::vector<cv::Vec3d> points;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const double d = (*lc)[i].x - r[i].x;
    const cv::Vec4d h = rig.rectification.disparity_to_depth *
                        cv::Vec4d((*lc)[i].x, (*lc)[i].y, d, 1);
    if (!(h[3] > 0)) {
      throw InvalidInput("'" + name +
                         "': the board's corners do not match between the "
                         "views (a corner at or behind infinity)");
    }
    points.emplace_back(h[0] / h[3], h[1] / h[3], h[2] / h[3]);
  }
  // The plane through them: the centroid and the direction of least spread.
  cv::Vec3d c(0, 0, 0);
  for (const auto& p : points) c += p;
  c /= static_cast<double>(points.size());
  cv::Mat a(static_cast<int>(points.size()), 3, CV_64F);
  for (int i = 0; i < a.rows; ++i) {
    for (int k = 0; k < 3; ++k) a.at<double>(i, k) = points[i][k] - c[k];
  }
  cv::SVD svd(a, cv::SVD::MODIFY_A);
  cv::Vec3d n(svd.vt.at<double>(2, 0),
              svd.vt.at<double>(2, 1),
              svd.vt.at<double>(2, 2));
  cloud::Plane plane;
  plane.normal = n;
  plane.offset_mm = -n.dot(c);
  if (plane.offset_mm < 0) {
    plane.normal = -n;
    plane.offset_mm = -plane.offset_mm;
  }
  RegisteredTable out;
  out.corners = static_cast<int>(points.size());
  out.rect_left_from_left = rig.rectification.rect_left_from_left;
  double sq = 0;
  for (const auto& p : points) {
    const double e = plane.normal.dot(p) + plane.offset_mm;
    sq += e * e;
  }
  out.plane_rms_mm = std::sqrt(sq / points.size());
  plane.inliers = points.size();
  plane.rms_mm = out.plane_rms_mm;
  // The square (spacing) as triangulated: neighbouring points along rows
  // and columns, each distance over the board's own between them.
  const std::vector<cv::Point3f> model = calib::BoardCornersInBoard(board);
  double sum = 0;
  int count = 0;
  auto add = [&](std::size_t i, std::size_t j) {
    const double d = cv::norm(model[i] - model[j]);
    sum += cv::norm(points[j] - points[i]) * square_mm / d;
    ++count;
  };
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const std::size_t i = board.index(x, y);
      if (x + 1 < cols) add(i, board.index(x + 1, y));
      if (y + 1 < rows) add(i, board.index(x, y + 1));
    }
  }
  out.square_mm_measured = sum / std::max(1, count);
  out.square_mm_given = square_mm;
  // The frame: origin at corner 0, x along its row (towards corner 1) in
  // the plane, z the plane's normal towards the cameras, y = z x x.
  const cv::Vec3d origin =
      points[0] -
      (plane.normal.dot(points[0]) + plane.offset_mm) * plane.normal;
  cv::Vec3d x_axis = points[board.index(cols - 1, 0)] - points[0];
  x_axis -= x_axis.dot(plane.normal) * plane.normal;
  x_axis /= cv::norm(x_axis);
  const cv::Vec3d z_axis = plane.normal;
  const cv::Vec3d y_axis = z_axis.cross(x_axis);
  cv::Matx33d rot;
  for (int k = 0; k < 3; ++k) {
    rot(0, k) = x_axis[k];
    rot(1, k) = y_axis[k];
    rot(2, k) = z_axis[k];
  }
  out.table = DescribeTablePlane(plane, rig, "board");
  out.table.frame = std::make_pair(rot, -(rot * origin));
  std::string why;
  TablePlaneOptions limits;
  if (!PlausibleTable(out.table, limits, &why)) {
    throw InvalidInput("'" + name + "': " + why);
  }
  return out;
}

void WriteTableFile(const std::string& path, const RegisteredTable& t) {
  cv::FileStorage fs(path,
                     cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
  if (!fs.isOpened()) throw IoError("'" + path + "': cannot be written");
  fs.writeComment(
      "stereocell table: the work table registered from a board "
      "lying on it (mm, left rectified frame)");
  fs << "table_normal" << cv::Mat(t.table.plane.normal);
  fs << "table_offset_mm" << t.table.plane.offset_mm;
  fs << "table_from_camera_rotation" << cv::Mat(t.table.frame->first);
  fs << "table_from_camera_translation_mm" << cv::Mat(t.table.frame->second);
  fs << "distance_mm" << t.table.distance_mm;
  fs << "tilt_deg" << t.table.tilt_deg;
  fs << "corners" << t.corners;
  fs << "plane_rms_mm" << t.plane_rms_mm;
  fs << "square_mm_given" << t.square_mm_given;
  fs << "square_mm_measured" << t.square_mm_measured;
  fs << "rect_left_from_left" << cv::Mat(t.rect_left_from_left);
}

TablePlane ReadTableFile(const std::string& path, const StereoRig* rig) {
  const std::string text = io::ReadFile(path);
  if (text.size() > (1u << 20)) {
    throw InvalidInput("'" + path + "': over 1 MiB; not a table file");
  }
  if (io::NestingDepth(text) > 64) {
    throw InvalidInput("'" + path +
                       "': nests past 64 levels; not a table file");
  }
  try {
    cv::FileStorage fs(text,
                       cv::FileStorage::READ | cv::FileStorage::MEMORY |
                           cv::FileStorage::FORMAT_YAML);
    cv::Mat n, r, t;
    double offset = 0;
    fs["table_normal"] >> n;
    fs["table_offset_mm"] >> offset;
    fs["table_from_camera_rotation"] >> r;
    fs["table_from_camera_translation_mm"] >> t;
    if (n.total() != 3 || r.total() != 9 || t.total() != 3 || !(offset > 0)) {
      throw InvalidInput("'" + path +
                         "': not a table file (table_normal, table_offset_mm "
                         "and the frame are needed; 'stereocell table' "
                         "writes one)");
    }
    cloud::Plane plane;
    n.convertTo(n, CV_64F);
    r.convertTo(r, CV_64F);
    t.convertTo(t, CV_64F);
    plane.normal = cv::Vec3d(n.reshape(1, 3));
    plane.offset_mm = offset;
    if (!(std::abs(cv::norm(plane.normal) - 1) < 1e-3)) {
      throw InvalidInput("'" + path + "': table_normal is not a unit vector");
    }
    TablePlane out;
    if (rig != nullptr) {
      out = DescribeTablePlane(plane, *rig, "board");
    } else {
      out.plane = plane;
      out.method = "board";
      out.tilt_deg = PlaneTiltDeg(plane);
    }
    out.frame = std::make_pair(cv::Matx33d(r.reshape(1, 3)),
                               cv::Vec3d(t.reshape(1, 3)));
    return out;
  } catch (const cv::Exception& e) {
    throw InvalidInput("'" + path + "': not a table file (" + e.msg + ")");
  }
}

}  // namespace stereocell::objects
