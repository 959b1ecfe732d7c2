#include "stereocell/core/triangle_mesh.h"

namespace stereocell {

void TriangleMesh::Append(const TriangleMesh& other) {
  const int base = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  colours.insert(colours.end(), other.colours.begin(), other.colours.end());
  for (const cv::Vec3i& f : other.faces) {
    faces.emplace_back(f[0] + base, f[1] + base, f[2] + base);
  }
}

}  // namespace stereocell
