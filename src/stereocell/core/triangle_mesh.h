// A coloured triangle mesh: the stage model's solids and, later, the cube
// model. Vertices in mm in the frame named by `frame`; faces index
// vertices counter-clockwise seen from outside.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace stereocell {

struct TriangleMesh {
  std::vector<cv::Point3f> vertices;
  std::vector<cv::Vec3b> colours;  // R, G, B, one per vertex
  std::vector<cv::Vec3i> faces;
  std::string frame = "table";

  // Appends `other` (its faces re-indexed).
  void Append(const TriangleMesh& other);
};

}  // namespace stereocell
