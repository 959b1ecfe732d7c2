#include "stereocell/cloud/outlier_filters.h"

#include "stereocell/cloud/neighbour_grid.h"
#include "stereocell/cloud/point_cloud.h"
#include "stereocell/cloud/voxel_grid.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/middlebury_calib.h"
#include "stereocell/stereo/sgm.h"

#include <gtest/gtest.h>
#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/geometry/PointCloud.h>

#include "tests/testing/testing.h"
#include <cmath>
#include <filesystem>
#include <numeric>

namespace stereocell::cloud {
namespace {

open3d::geometry::PointCloud ToOpen3d(const std::vector<cv::Point3f>& pts) {
  open3d::geometry::PointCloud o;
  for (const auto& p : pts) o.points_.emplace_back(p.x, p.y, p.z);
  return o;
}

// Points whose verdicts differ between the two index lists.
std::size_t Disagreements(const std::vector<std::size_t>& a,
                          const std::vector<std::size_t>& b,
                          std::size_t n) {
  std::vector<int> mark(n, 0);
  for (std::size_t i : a) mark[i] += 1;
  for (std::size_t i : b) mark[i] += 2;
  std::size_t differ = 0;
  for (int m : mark) differ += m == 1 || m == 2;
  return differ;
}

// Open3D's RemoveRadiusOutliers rule from its k-d tree, one point after
// the other. The function itself is not a usable reference: its OpenMP
// loop writes a std::vector<bool> from several threads, and on 30 points
// on a line it dropped a point that has 17 neighbours in 81 of 200 runs
// (Open3D 0.16, 2 threads).
std::vector<std::size_t> RadiusReference(const open3d::geometry::PointCloud& o,
                                         int min_points,
                                         double radius) {
  const open3d::geometry::KDTreeFlann tree(o);
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < o.points_.size(); ++i) {
    std::vector<int> index;
    std::vector<double> d2;
    if (tree.SearchRadius(o.points_[i], radius, index, d2) > min_points) {
      kept.push_back(i);
    }
  }
  return kept;
}

// The statistical and radius filters keep exactly Open3D's points on
// `pts` for a range of parameters. Tolerance: none; only a point whose
// mean distance lies within 1e-12 of the threshold could go the other way.
void ExpectSameAsOpen3d(const std::vector<cv::Point3f>& pts,
                        const std::string& what) {
  const open3d::geometry::PointCloud o = ToOpen3d(pts);
  for (int k : {1, 2, 6, 20, 48}) {
    for (double std_ratio : {0.5, 2.0}) {
      const auto ours = StatisticalOutlierInliers(pts, k, std_ratio);
      const auto [cloud, theirs] =
          o.RemoveStatisticalOutliers(static_cast<std::size_t>(k), std_ratio);
      EXPECT_EQ(Disagreements(ours, theirs, pts.size()), 0u)
          << what << " k=" << k << " std=" << std_ratio << ": ours keep "
          << ours.size() << ", Open3D " << theirs.size();
    }
  }
  for (int min_points : {1, 4, 16}) {
    for (double radius : {1.0, 4.0, 12.0}) {
      const auto ours = RadiusOutlierInliers(pts, min_points, radius);
      const auto theirs = RadiusReference(o, min_points, radius);
      EXPECT_EQ(Disagreements(ours, theirs, pts.size()), 0u)
          << what << " min_points=" << min_points << " radius=" << radius
          << ": ours keep " << ours.size() << ", Open3D " << theirs.size();
    }
  }
}

// A noisy table with a box on it, a 1-D wire, a sparse far cluster and
// uniform outliers: surface, line and volume densities, and points the
// 5x5x5 block cannot answer.
std::vector<cv::Point3f> MixedCloud(int n, uint64_t seed) {
  cv::RNG rng(seed);
  std::vector<cv::Point3f> pts;
  auto add = [&](double x, double y, double z) {
    pts.emplace_back(
        static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  };
  for (int i = 0; i < n; ++i) {
    add(rng.uniform(-300.0, 300.0),
        rng.uniform(-200.0, 200.0),
        650 + rng.gaussian(0.5));
  }
  for (int i = 0; i < n / 10; ++i) {
    add(rng.uniform(50.0, 110.0),
        rng.uniform(-20.0, 40.0),
        610 + rng.gaussian(0.5));
  }
  for (int i = 0; i < n / 50; ++i) add(rng.uniform(-300.0, 300.0), 150, 620);
  for (int i = 0; i < 40; ++i) {
    add(2000 + rng.gaussian(30.0),
        rng.gaussian(30.0),
        900 + rng.gaussian(30.0));
  }
  for (int i = 0; i < n / 100; ++i) {
    add(rng.uniform(-300.0, 300.0),
        rng.uniform(-200.0, 200.0),
        rng.uniform(300.0, 640.0));
  }
  return pts;
}

TEST(OutlierFilters, SameAsOpen3dOnSurfacesLinesAndOutliers) {
  ExpectSameAsOpen3d(MixedCloud(20000, 4), "mixed cloud");
}

// A dense table in a sparse haze over a 10 m cube: too many points for the
// cell blocks to answer and for a scan of the cloud each, so the k-d tree
// answers them.
TEST(OutlierFilters, SameAsOpen3dOnADenseTableInASparseHaze) {
  std::vector<cv::Point3f> pts = MixedCloud(10000, 6);
  cv::RNG rng(7);
  for (int i = 0; i < 12000; ++i) {
    pts.emplace_back(static_cast<float>(rng.uniform(-5000.0, 5000.0)),
                     static_cast<float>(rng.uniform(-5000.0, 5000.0)),
                     static_cast<float>(rng.uniform(0.0, 10000.0)));
  }
  ExpectSameAsOpen3d(pts, "table in a haze");
}

TEST(OutlierFilters, SameAsOpen3dOnTinyAndOneDimensionalClouds) {
  std::vector<cv::Point3f> line;
  for (int i = 0; i < 30; ++i) line.emplace_back(0.7f * i, 0.0f, 500.0f);
  ExpectSameAsOpen3d(line, "30 points on a line");
  std::vector<cv::Point3f> few = {{0, 0, 0}, {1, 0, 0}, {0, 3, 0}};
  ExpectSameAsOpen3d(few, "3 points");
}

// The mean distances themselves against Open3D's k-d tree, to the last
// bits (the sums run in another order).
TEST(NeighbourGrid, MeanDistancesEqualTheKdTreeSums) {
  const auto pts = MixedCloud(5000, 8);
  const open3d::geometry::PointCloud o = ToOpen3d(pts);
  const open3d::geometry::KDTreeFlann tree(o);
  const auto mean = MeanNeighbourDistances(pts, 10);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    std::vector<int> index;
    std::vector<double> d2;
    tree.SearchKNN(o.points_[i], 10, index, d2);
    double sum = 0;
    for (double d : d2) sum += std::sqrt(d);
    differ += !(std::abs(mean[i] - sum / 10) <= 1e-12 * (sum / 10));
  }
  EXPECT_EQ(differ, 0u);
}

// A real cloud: our matcher on a Middlebury pair without hole filling, so
// the cloud keeps the matcher's real outliers; raw and voxel-downsampled.
TEST(OutlierFilters, SameAsOpen3dOnARealMatcherCloud) {
  STEREOCELL_REQUIRE_DATA(dir, "middlebury/eval3-trainingQ/Motorcycle");
  const io::MiddleburyCalib calib = io::ReadMiddleburyCalib(dir + "/calib.txt");
  const cv::Mat left = io::ReadImage(dir + "/im0.png");
  const cv::Mat right = io::ReadImage(dir + "/im1.png");
  stereo::SgmOptions o;
  o.range = {0, 80};
  o.refine.fill_holes = false;
  o.refine.median_size = 0;
  const cv::Mat d = stereo::ComputeSgm(o, left, right);
  const PointSet cloud = Flatten(Reproject(
      d, io::MiddleburyRig(calib).rectification.disparity_to_depth, left));
  ASSERT_GT(cloud.size(), 100000u);
  const open3d::geometry::PointCloud raw = ToOpen3d(cloud.points);
  for (int k : {8, 20}) {
    const auto ours = StatisticalOutlierInliers(cloud.points, k, 2.0);
    const auto [kept, theirs] =
        raw.RemoveStatisticalOutliers(static_cast<std::size_t>(k), 2.0);
    EXPECT_EQ(Disagreements(ours, theirs, cloud.size()), 0u) << "k=" << k;
    EXPECT_LT(ours.size(), cloud.size());  // the matcher's outliers go
  }
  const auto ours = RadiusOutlierInliers(cloud.points, 6, 8.0);
  EXPECT_EQ(Disagreements(ours, RadiusReference(raw, 6, 8.0), cloud.size()),
            0u);
  const PointSet down = VoxelDownsample(cloud, 5.0);
  ExpectSameAsOpen3d(down.points, "voxel cloud");
}

}  // namespace
}  // namespace stereocell::cloud
