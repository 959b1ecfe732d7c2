// Voxel downsampling: one point per occupied cubic cell, the mean of the
// cell's points and colours. The cells are Open3D's (edge voxel_mm from the
// cloud's minimum corner minus half an edge), so the result is the same
// point set as open3d::geometry::PointCloud::VoxelDownSample (tested);
// cells come out in the order of their first point. An open-addressing
// hash over 63-bit cell keys (cell_table.h) with a last-cell shortcut
// instead of Open3D's unordered_map, on two threads: on a 1280 x 960
// frame's 1.2 M points with 2 mm cells, 20 ms against Open3D's 103 ms
// (bench/cloud/cloud_bench.cc).
#pragma once

#include "stereocell/core/point_set.h"

namespace stereocell::cloud {

// Throws InvalidConfiguration unless voxel_mm > 0, and InvalidInput when
// the cloud spans more than 2^21 cells along an axis.
PointSet VoxelDownsample(const PointSet& cloud, double voxel_mm);

}  // namespace stereocell::cloud
