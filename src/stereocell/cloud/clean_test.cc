#include "stereocell/cloud/clean.h"

#include "stereocell/core/error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <tuple>

namespace stereocell::cloud {
namespace {

// A table tilted by a few degrees, 600 mm from the camera, with a box top
// 40 mm above it around (100, 50) and far outliers.
struct Stage {
  PointSet cloud;
  cv::Vec3d normal;  // towards the camera
  double offset = 600;
  std::size_t table_points = 0, box_points = 0, outliers = 0;
};

Stage MakeStage() {
  Stage s;
  s.normal = cv::normalize(cv::Vec3d(0.04, 0.03, -1.0));
  cv::RNG rng(9);
  auto on_plane = [&](double x, double y, double height) {
    // The point at (x, y) whose signed distance to the table is `height`.
    const double z =
        -(s.offset - height + s.normal[0] * x + s.normal[1] * y) / s.normal[2];
    return cv::Point3f(
        static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  };
  for (int i = 0; i < 30000; ++i) {
    s.cloud.points.push_back(on_plane(rng.uniform(-300.0, 300.0),
                                      rng.uniform(-200.0, 200.0),
                                      rng.gaussian(0.3)));
    ++s.table_points;
  }
  for (int i = 0; i < 3000; ++i) {
    s.cloud.points.push_back(on_plane(rng.uniform(80.0, 120.0),
                                      rng.uniform(30.0, 70.0),
                                      40.0 + rng.gaussian(0.3)));
    ++s.box_points;
  }
  for (int i = 0; i < 60; ++i) {
    s.cloud.points.emplace_back(static_cast<float>(rng.uniform(-300.0, 300.0)),
                                static_cast<float>(rng.uniform(-200.0, 200.0)),
                                static_cast<float>(rng.uniform(100.0, 400.0)));
    ++s.outliers;
  }
  s.cloud.colours.assign(s.cloud.size(), cv::Vec3b(10, 20, 30));
  return s;
}

TEST(Clean, TableFrameHasTheTableAtZeroAndTheBoxAtItsHeight) {
  const Stage s = MakeStage();
  CleanOptions o;
  const CleanResult r = Clean(s.cloud, o);
  ASSERT_TRUE(r.table.has_value());
  EXPECT_EQ(r.cloud.frame, "table");
  int table_ok = 0, box_ok = 0;
  for (std::size_t i = 0; i < s.table_points; ++i) {
    table_ok += std::abs(r.cloud.points[i].z) < 1.5f;
  }
  for (std::size_t i = s.table_points; i < s.table_points + s.box_points; ++i) {
    box_ok += std::abs(r.cloud.points[i].z - 40.0f) < 1.5f;
  }
  EXPECT_GT(table_ok, 0.99 * s.table_points);
  EXPECT_GT(box_ok, 0.99 * s.box_points);
  // The camera centre is straight above the origin, at its distance.
  const cv::Vec3d camera = r.rotation * cv::Vec3d(0, 0, 0) + r.translation_mm;
  EXPECT_NEAR(camera[0], 0, 1e-9);
  EXPECT_NEAR(camera[1], 0, 1e-9);
  EXPECT_NEAR(camera[2], s.offset, 0.5);
  EXPECT_EQ(r.cloud.colours.size(), r.cloud.size());
}

TEST(Clean, RemovingTheTableKeepsWhatStandsOnIt) {
  const Stage s = MakeStage();
  CleanOptions o;
  o.remove_table = true;
  o.outlier_neighbours = 20;
  const CleanResult r = Clean(s.cloud, o);
  int box = 0;
  for (const auto& p : r.cloud.points) box += std::abs(p.z - 40.0f) < 1.5f;
  EXPECT_GT(box, 0.95 * s.box_points);
  EXPECT_LT(r.cloud.size(), s.box_points + s.outliers / 2);
  ASSERT_GE(r.steps.size(), 3u);
  EXPECT_EQ(r.steps[0].name, "statistical outlier removal");
  EXPECT_EQ(r.steps[0].points_in, s.cloud.size());
  EXPECT_LT(r.steps[0].points_out, r.steps[0].points_in);
}

// Open3D's voxel grid: cells of voxel_mm from min_bound - voxel_mm / 2.
// Two walls beside the table, each with more points than the table: the
// table is still found, and both walls go.
TEST(Clean, WallsGoAndTheTableStays) {
  Stage s = MakeStage();
  cv::RNG rng(11);
  const std::size_t before = s.cloud.size();
  for (int i = 0; i < 35000; ++i) {
    s.cloud.points.emplace_back(310.0f + static_cast<float>(rng.gaussian(0.3)),
                                static_cast<float>(rng.uniform(-200.0, 200.0)),
                                static_cast<float>(rng.uniform(350.0, 600.0)));
    s.cloud.points.emplace_back(static_cast<float>(rng.uniform(-300.0, 300.0)),
                                -210.0f + static_cast<float>(rng.gaussian(0.3)),
                                static_cast<float>(rng.uniform(350.0, 600.0)));
  }
  s.cloud.colours.resize(s.cloud.size(), cv::Vec3b(1, 2, 3));
  CleanOptions o;
  o.remove_walls = 3;
  const CleanResult r = Clean(s.cloud, o);
  ASSERT_TRUE(r.table.has_value());
  EXPECT_NEAR(r.table->offset_mm, s.offset, 0.3);
  EXPECT_EQ(r.walls.size(), 2u);
  // What is left: the table, the box and the few outliers, in table frame.
  EXPECT_NEAR(static_cast<double>(r.cloud.size()),
              static_cast<double>(before),
              0.01 * before);
  for (const auto& w : r.walls) EXPECT_LT(std::abs(w.normal[2]), 0.05);
}

TEST(Clean, VoxelDownsampleLeavesOnePointPerOccupiedVoxel) {
  const Stage s = MakeStage();
  CleanOptions o;
  o.voxel_mm = 10;
  o.fit_table = false;
  o.frame = CleanFrame::kCamera;
  const CleanResult r = Clean(s.cloud, o);
  cv::Point3d lo(1e9, 1e9, 1e9);
  for (const auto& p : s.cloud.points) {
    lo = {std::min<double>(lo.x, p.x),
          std::min<double>(lo.y, p.y),
          std::min<double>(lo.z, p.z)};
  }
  std::set<std::tuple<long, long, long>> cells;
  for (const auto& p : s.cloud.points) {
    cells.emplace(static_cast<long>(std::floor((p.x - lo.x + 5) / 10)),
                  static_cast<long>(std::floor((p.y - lo.y + 5) / 10)),
                  static_cast<long>(std::floor((p.z - lo.z + 5) / 10)));
  }
  EXPECT_EQ(r.cloud.size(), cells.size());
}

TEST(Clean, MinimumCornerStartsEveryAxisAtZero) {
  const Stage s = MakeStage();
  CleanOptions o;
  o.frame = CleanFrame::kMinCorner;
  o.fit_table = false;
  const CleanResult r = Clean(s.cloud, o);
  cv::Point3f lo(1e9f, 1e9f, 1e9f);
  for (const auto& p : r.cloud.points) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
  }
  EXPECT_EQ(lo, cv::Point3f(0, 0, 0));
}

// Many identical points (where a k-d tree neighbour search crawls): the
// outlier filters end at once, copies share their point's verdict.
TEST(Clean, OutlierFiltersEndOnDuplicatedPoints) {
  PointSet dup;
  for (int i = 0; i < 200000; ++i) {
    dup.points.emplace_back(i % 2 ? cv::Point3f(1, 2, 3)
                                  : cv::Point3f(4, 5, 6));
  }
  dup.points.emplace_back(400, 500, 600);  // far from both
  CleanOptions o;
  o.fit_table = false;
  o.frame = CleanFrame::kCamera;
  o.outlier_neighbours = 2;  // itself and the nearest other
  o.outlier_std_ratio = 0.5;
  o.radius_min_points = 1;
  o.radius_mm = 10;
  const CleanResult r = Clean(dup, o);
  EXPECT_EQ(r.cloud.size(), 200000u);  // the far point goes, copies stay
}

TEST(Clean, CropAndDegenerateInput) {
  const Stage s = MakeStage();
  CleanOptions o;
  o.crop = cv::Vec6d(-1000, -1000, 20, 1000, 1000, 60);  // the box only
  const CleanResult r = Clean(s.cloud, o);
  EXPECT_NEAR(static_cast<double>(r.cloud.size()),
              static_cast<double>(s.box_points),
              0.02 * s.box_points);
  o.crop = cv::Vec6d(5000, 5000, 5000, 6000, 6000, 6000);
  EXPECT_THROW(Clean(s.cloud, o), InvalidInput);  // leaves no point
  EXPECT_THROW(Clean(PointSet(), {}), InvalidInput);
  PointSet same;
  same.points.assign(200000, cv::Point3f(1, 2, 3));
  EXPECT_THROW(Clean(same, {}), InvalidInput);
  CleanOptions bad;
  bad.fit_table = false;  // the table frame needs the plane
  EXPECT_THROW(Clean(s.cloud, bad), InvalidConfiguration);
}

}  // namespace
}  // namespace stereocell::cloud
