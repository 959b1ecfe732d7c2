#include "stereocell/synth/render.h"

#include "stereocell/core/options.h"
#include "stereocell/core/parallel.h"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>

namespace stereocell::synth {

// Unit rays (camera frame) through distorted pixel positions: the
// Brown-Conrady model (k1 k2 p1 p2 k3) inverted by Newton's method on the
// 2 x 2 system until the step is below 1e-12 (normalised units, ~1e-9 px),
// with the plain fixed-point iteration as the fallback where Newton does
// not converge (a distortion that folds over). Written here rather than
// with cv::undistortPoints, which took 18 s for the 11 M rays of one
// 1280x960 stage on this machine and did not parallelise. Newton, each
// solve started from the last sample's, took the 24-view calibration test
// under ASan from 177 to 144 s (with the per-thread buffers below).
namespace {

void PixelRaysInto(const CameraModel& camera,
                   const std::vector<cv::Point2d>& pixels,
                   std::vector<cv::Vec3d>* out) {
  const cv::Matx33d& k = camera.camera_matrix;
  double d[5] = {0, 0, 0, 0, 0};
  for (int i = 0;
       i < std::min<int>(5, static_cast<int>(camera.distortion.total()));
       ++i) {
    d[i] = camera.distortion.at<double>(i);
  }
  const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d[4];
  const double fx = k(0, 0), fy = k(1, 1), cx = k(0, 2), cy = k(1, 2),
               skew = k(0, 1);
  std::vector<cv::Vec3d>& rays = *out;
  rays.clear();
  rays.reserve(pixels.size());
  // Each solve starts from the last one moved by the step between the two
  // distorted positions: neighbouring samples then converge in 2 steps.
  double last_xd = 0, last_yd = 0, last_x = 0, last_y = 0;
  for (const auto& p : pixels) {
    const double yd = (p.y - cy) / fy;
    const double xd = (p.x - cx - skew * yd) / fx;
    double x = last_x + (xd - last_xd), y = last_y + (yd - last_yd);
    bool converged = false;
    for (int it = 0; it < 20 && !converged; ++it) {
      const double r2 = x * x + y * y;
      const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
      const double dradial = k1 + r2 * (2 * k2 + r2 * 3 * k3);  // d/d(r2)
      const double ex =
          x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) - xd;
      const double ey =
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y - yd;
      const double jxx = radial + 2 * x * x * dradial + 2 * p1 * y + 6 * p2 * x;
      const double jxy = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
      const double jyy = radial + 2 * y * y * dradial + 6 * p1 * y + 2 * p2 * x;
      const double det = jxx * jyy - jxy * jxy;  // the Jacobian is symmetric
      if (!(std::abs(det) > 1e-12)) break;
      const double sx = (jyy * ex - jxy * ey) / det;
      const double sy = (jxx * ey - jxy * ex) / det;
      x -= sx;
      y -= sy;
      converged = std::abs(sx) + std::abs(sy) < 1e-12;
    }
    if (!converged) {
      x = xd;
      y = yd;
      for (int it = 0; it < 50; ++it) {
        const double r2 = x * x + y * y;
        const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
        const double dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
        const double dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
        const double nx = (xd - dx) / radial, ny = (yd - dy) / radial;
        const double step = std::abs(nx - x) + std::abs(ny - y);
        x = nx;
        y = ny;
        if (step < 1e-12) break;
      }
    }
    last_xd = xd;
    last_yd = yd;
    last_x = x;
    last_y = y;
    const cv::Vec3d r(x, y, 1.0);
    rays.push_back(r / cv::norm(r));
  }
}

}  // namespace

std::vector<cv::Vec3d> PixelRays(const CameraModel& camera,
                                 const std::vector<cv::Point2d>& pixels) {
  std::vector<cv::Vec3d> rays;
  PixelRaysInto(camera, pixels, &rays);
  return rays;
}

bool RenderOptions::Check(std::string* error) const {
  if (samples_per_axis < 1 || samples_per_axis > 8) {
    return ViolatedConstraint(error,
                              "RenderOptions",
                              "samples_per_axis",
                              samples_per_axis,
                              "1 <= samples_per_axis <= 8");
  }
  if (!(noise_sigma >= 0)) {
    return ViolatedConstraint(
        error, "RenderOptions", "noise_sigma", noise_sigma, "noise_sigma >= 0");
  }
  return true;
}

RenderedView RenderView(const Scene& scene,
                        const CameraModel& camera,
                        cv::Size image_size,
                        const cv::Matx33d& table_from_camera_rotation,
                        const cv::Vec3d& table_from_camera_translation_mm,
                        const RenderOptions& options) {
  CheckOptionsOrThrow(options);
  const SceneTracer tracer(scene);
  const int s = options.samples_per_axis;
  RenderedView out;
  cv::Mat colour(image_size, CV_64FC3);
  out.depth.create(image_size, CV_32F);
  out.object.create(image_size, CV_16S);
  const cv::Vec3d optical_axis =
      table_from_camera_rotation * cv::Vec3d(0, 0, 1);
  const cv::Vec3d& origin = table_from_camera_translation_mm;
  ParallelFor(static_cast<std::size_t>(image_size.height), [&](std::size_t y) {
    const int row = static_cast<int>(y);
    // The pixel centre first, then the s x s sub-pixel samples. The
    // buffers are kept by each thread: a row's are about 0.5 MB, and
    // allocating them for every row cost a tenth of the render in page
    // faults.
    thread_local std::vector<cv::Point2d> pixels;
    thread_local std::vector<cv::Vec3d> rays;
    pixels.clear();
    pixels.reserve(static_cast<std::size_t>(image_size.width) * (s * s + 1));
    for (int x = 0; x < image_size.width; ++x) {
      pixels.emplace_back(x, row);
      for (int j = 0; j < s; ++j) {
        for (int i = 0; i < s; ++i) {
          pixels.emplace_back(x + (i + 0.5) / s - 0.5,
                              row + (j + 0.5) / s - 0.5);
        }
      }
    }
    PixelRaysInto(camera, pixels, &rays);
    std::size_t k = 0;
    for (int x = 0; x < image_size.width; ++x) {
      const cv::Vec3d centre_dir = table_from_camera_rotation * rays[k++];
      const auto centre_hit = tracer.Intersect(origin, centre_dir);
      out.depth.at<float>(row, x) =
          centre_hit ? static_cast<float>(
                           (centre_hit->point - origin).dot(optical_axis))
                     : NAN;
      out.object.at<int16_t>(row, x) =
          centre_hit ? static_cast<int16_t>(centre_hit->object) : INT16_MIN;
      cv::Vec3d sum(0, 0, 0);
      for (int n = 0; n < s * s; ++n) {
        const cv::Vec3d dir = table_from_camera_rotation * rays[k++];
        const auto hit = tracer.Intersect(origin, dir);
        if (hit) sum += tracer.Shade(*hit);
      }
      colour.at<cv::Vec3d>(row, x) = sum * (255.0 / (s * s));
    }
  });
  if (options.noise_sigma > 0) {
    cv::Mat noise(image_size, CV_64FC3);
    cv::RNG rng(options.noise_seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, options.noise_sigma);
    colour += noise;
  }
  colour.convertTo(out.image, CV_8UC3);  // rounds and saturates
  return out;
}

StereoViews RenderStereo(const Scene& scene,
                         const SynthRig& rig,
                         RenderOptions options,
                         uint32_t noise_seed) {
  StereoViews views;
  options.noise_seed = noise_seed;
  views.left = RenderView(scene,
                          rig.rig.left,
                          rig.rig.image_size,
                          rig.table_from_left_rotation,
                          rig.table_from_left_translation_mm,
                          options);
  options.noise_seed = noise_seed + 1;
  views.right = RenderView(scene,
                           rig.rig.right,
                           rig.rig.image_size,
                           rig.table_from_right_rotation(),
                           rig.table_from_right_translation_mm(),
                           options);
  return views;
}

RectifiedTruth RenderRectifiedTruth(const Scene& scene,
                                    const StereoRig& rig,
                                    const SynthRig& truth) {
  STEREOCELL_CHECK(rig.has_rectification);
  const cv::Matx33d& table_from_left_rotation = truth.table_from_left_rotation;
  const cv::Vec3d& table_from_left_mm = truth.table_from_left_translation_mm;
  const cv::Vec3d true_right_centre_mm =
      truth.table_from_right_translation_mm();
  const SceneTracer tracer(scene);
  const Rectification& r = rig.rectification;
  const cv::Matx33d k_rect(r.projection_left(0, 0),
                           r.projection_left(0, 1),
                           r.projection_left(0, 2),
                           r.projection_left(1, 0),
                           r.projection_left(1, 1),
                           r.projection_left(1, 2),
                           0,
                           0,
                           1);
  const cv::Matx33d k_inv = k_rect.inv();
  // rect -> left camera -> table.
  const cv::Matx33d table_from_rect =
      table_from_left_rotation * r.rect_left_from_left.t();
  const cv::Matx33d rect_from_table = table_from_rect.t();
  RectifiedTruth out;
  const cv::Size size = rig.image_size;
  out.disparity.create(size, CV_32F);
  out.depth.create(size, CV_32F);
  out.visibility.create(size, CV_8U);
  ParallelFor(static_cast<std::size_t>(size.height), [&](std::size_t y) {
    const int row = static_cast<int>(y);
    for (int x = 0; x < size.width; ++x) {
      cv::Vec3d dir = table_from_rect * (k_inv * cv::Vec3d(x, row, 1));
      dir /= cv::norm(dir);
      const auto hit = tracer.Intersect(table_from_left_mm, dir);
      if (!hit) {
        out.disparity.at<float>(row, x) = NAN;
        out.depth.at<float>(row, x) = NAN;
        out.visibility.at<uchar>(row, x) = 0;
        continue;
      }
      const cv::Vec3d in_rect =
          rect_from_table * (hit->point - table_from_left_mm);
      const cv::Vec4d h(in_rect[0], in_rect[1], in_rect[2], 1);
      const cv::Vec3d right = r.projection_right * h;
      out.disparity.at<float>(row, x) =
          static_cast<float>(x - right[0] / right[2]);
      out.depth.at<float>(row, x) = static_cast<float>(in_rect[2]);
      // Seen by the right camera when nothing stands between.
      cv::Vec3d to_point = hit->point - true_right_centre_mm;
      const double length = cv::norm(to_point);
      to_point /= length;
      const auto blocker = tracer.Intersect(true_right_centre_mm, to_point);
      // ... and when its match lies inside the right image (Middlebury's
      // nonocc masks exclude the left band whose match is off-image too).
      const double x_right = right[0] / right[2];
      const bool visible = (!blocker || blocker->distance > length - 0.05) &&
                           x_right >= 0 && x_right <= size.width - 1;
      out.visibility.at<uchar>(row, x) = visible ? 255 : 128;
    }
  });
  return out;
}

}  // namespace stereocell::synth
