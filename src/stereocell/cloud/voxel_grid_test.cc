#include "stereocell/cloud/voxel_grid.h"

#include "stereocell/core/error.h"

#include <gtest/gtest.h>
#include <open3d/geometry/PointCloud.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

namespace stereocell::cloud {
namespace {

// The same cells and the same means as Open3D's VoxelDownSample on the same
// cloud (order aside).
TEST(VoxelGrid, SamePointsAsOpen3d) {
  cv::RNG rng(2);
  PointSet c;
  for (int i = 0; i < 50000; ++i) {
    c.points.emplace_back(static_cast<float>(rng.uniform(-250.0, 250.0)),
                          static_cast<float>(rng.uniform(-200.0, 200.0)),
                          static_cast<float>(rng.uniform(500.0, 700.0)));
    c.colours.emplace_back(
        rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256));
  }
  for (double voxel : {3.0, 10.0, 37.5}) {
    const PointSet ours = VoxelDownsample(c, voxel);
    open3d::geometry::PointCloud o;
    for (const auto& p : c.points) o.points_.emplace_back(p.x, p.y, p.z);
    for (const auto& k : c.colours) {
      o.colors_.emplace_back(k[0] / 255.0, k[1] / 255.0, k[2] / 255.0);
    }
    const auto theirs = o.VoxelDownSample(voxel);
    ASSERT_EQ(ours.size(), theirs->points_.size()) << voxel;
    // Each mean lies in its cell: match the two sets cell by cell.
    const Eigen::Vector3d lo =
        o.GetMinBound() - Eigen::Vector3d::Constant(voxel / 2);
    auto cell = [&](double x, double y, double z) {
      return std::make_tuple(
          static_cast<long>(std::floor((x - lo.x()) / voxel)),
          static_cast<long>(std::floor((y - lo.y()) / voxel)),
          static_cast<long>(std::floor((z - lo.z()) / voxel)));
    };
    std::map<std::tuple<long, long, long>, Eigen::Vector3d> theirs_by_cell;
    for (const auto& p : theirs->points_) {
      theirs_by_cell[cell(p.x(), p.y(), p.z())] = p;
    }
    int differ = 0;
    for (const auto& p : ours.points) {
      const auto it = theirs_by_cell.find(cell(p.x, p.y, p.z));
      if (it == theirs_by_cell.end() ||
          (it->second - Eigen::Vector3d(p.x, p.y, p.z)).norm() > 1e-3) {
        ++differ;
      }
    }
    EXPECT_EQ(differ, 0) << voxel;
  }
}

TEST(VoxelGrid, OnePointPerCellWithTheMean) {
  PointSet c;
  c.points = {{0.1f, 0.1f, 0.1f}, {0.3f, 0.1f, 0.1f}, {5.0f, 5.0f, 5.0f}};
  c.colours.emplace_back(10, 0, 0);
  c.colours.emplace_back(20, 0, 0);
  c.colours.emplace_back(0, 0, 255);
  const PointSet v = VoxelDownsample(c, 1.0);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_FLOAT_EQ(v.points[0].x, 0.2f);
  EXPECT_EQ(v.colours[0][0], 15);
  EXPECT_THROW(VoxelDownsample(c, 0), InvalidConfiguration);
  EXPECT_THROW(VoxelDownsample(c, 1e-9), InvalidInput);  // too many cells
  EXPECT_EQ(VoxelDownsample(PointSet(), 1).size(), 0u);
}

}  // namespace
}  // namespace stereocell::cloud
