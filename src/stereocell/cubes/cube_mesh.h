// The cube model as a triangle mesh for MeshLab: every face a cube shows
// (not against another cube or the table) as a coloured square inside a
// dark frame, so that single cubes stay visible.
#pragma once

#include "stereocell/core/triangle_mesh.h"
#include "stereocell/cubes/cube_model.h"

#include <vector>

namespace stereocell::cubes {

struct CubeMeshOptions {
  double border = 0.08;  // frame width, a share of the cube edge
  cv::Vec3b border_colour{40, 40, 40};
};

// Colours by level (k) unless `colours` gives one per cube.
TriangleMesh CubeMesh(const CubeModel& model,
                      const CubeMeshOptions& options = {},
                      const std::vector<cv::Vec3b>& colours = {});

// The level colour the mesh and the centres use.
cv::Vec3b LevelColour(int k, int levels);

}  // namespace stereocell::cubes
