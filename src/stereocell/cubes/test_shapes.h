// Cube shapes for the repair and assembly tests: boxes, pyramids, L, T and
// U shapes, overhangs, a table, a chair with a handle, towers, terrain,
// scattered cells and shells.
#pragma once

#include "stereocell/cubes/cube_model.h"

#include <string>
#include <vector>

namespace stereocell::cubes {

struct NamedShape {
  std::string name;
  CubeModel model;  // as drawn: may float, may be in parts (repair's job)
};

std::vector<NamedShape> TestShapes();

// A model from cells (dims and origin set from them).
CubeModel ModelOf(const std::vector<cv::Vec3i>& cells, double cube_mm = 10);

}  // namespace stereocell::cubes
