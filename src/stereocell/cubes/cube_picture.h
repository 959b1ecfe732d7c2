// A picture of a cube model: an isometric view (the viewer up at +x, +y,
// +z), each cube's top and two sides shaded, with dark edges.
#pragma once

#include "stereocell/cubes/cube_model.h"

#include <opencv2/core.hpp>

#include <vector>

namespace stereocell::cubes {

// Colours by level unless `colours` gives one (RGB) per cube; the picture
// is `width` pixels wide (BGR).
cv::Mat DrawCubes(const CubeModel& model,
                  int width = 1000,
                  const std::vector<cv::Vec3b>& colours = {});

}  // namespace stereocell::cubes
