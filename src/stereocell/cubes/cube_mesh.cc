#include "stereocell/cubes/cube_mesh.h"

#include "stereocell/cubes/lattice.h"

#include <algorithm>
#include <set>
#include <tuple>

namespace stereocell::cubes {

cv::Vec3b LevelColour(int k, int levels) {
  // Blue at the table to orange at the top.
  const double t = levels > 1 ? static_cast<double>(k) / (levels - 1) : 0.0;
  return {static_cast<uchar>(60 + 195 * t),
          static_cast<uchar>(130 + 40 * t),
          static_cast<uchar>(230 - 190 * t)};
}

TriangleMesh CubeMesh(const CubeModel& model,
                      const CubeMeshOptions& o,
                      const std::vector<cv::Vec3b>& colours) {
  TriangleMesh mesh;
  mesh.frame = "table";
  std::set<std::tuple<int, int, int>> occupied;
  for (const auto& c : model.cubes) occupied.insert({c[0], c[1], c[2]});
  const float s = static_cast<float>(model.cube_mm);
  const float inset = static_cast<float>(o.border) * s;
  const auto& dirs = FaceDirections();
  for (std::size_t n = 0; n < model.cubes.size(); ++n) {
    const Cell& c = model.cubes[n];
    const cv::Vec3b colour =
        n < colours.size() ? colours[n]
                           : LevelColour(c[2], std::max(1, model.dims[2]));
    const cv::Point3d lo = model.Centre(c) - cv::Point3d(s / 2, s / 2, s / 2);
    for (int d = 0; d < 6; ++d) {
      const Cell q = c + dirs[d];
      if (q[2] < 0 || occupied.count({q[0], q[1], q[2]})) continue;
      // The face's plane axis, side, and its two in-plane axes, ordered so
      // that (u, v, normal) is right-handed.
      const int axis = d / 2;
      const bool plus = d % 2 == 1;
      int u = (axis + 1) % 3, v = (axis + 2) % 3;
      if (!plus) std::swap(u, v);
      auto corner = [&](float a, float b) {
        cv::Point3f p(static_cast<float>(lo.x),
                      static_cast<float>(lo.y),
                      static_cast<float>(lo.z));
        float* xyz[3] = {&p.x, &p.y, &p.z};
        *xyz[axis] += plus ? s : 0.0f;
        *xyz[u] += a;
        *xyz[v] += b;
        return p;
      };
      const float a0 = 0, a1 = inset, a2 = s - inset, a3 = s;
      const int base = static_cast<int>(mesh.vertices.size());
      // 0-3 outer ring, 4-7 inner ring (frame colour), 8-11 inner square.
      const float outer[4][2] = {{a0, a0}, {a3, a0}, {a3, a3}, {a0, a3}};
      const float inner[4][2] = {{a1, a1}, {a2, a1}, {a2, a2}, {a1, a2}};
      for (const auto& p : outer) {
        mesh.vertices.push_back(corner(p[0], p[1]));
        mesh.colours.push_back(o.border_colour);
      }
      for (const auto& p : inner) {
        mesh.vertices.push_back(corner(p[0], p[1]));
        mesh.colours.push_back(o.border_colour);
      }
      for (const auto& p : inner) {
        mesh.vertices.push_back(corner(p[0], p[1]));
        mesh.colours.push_back(colour);
      }
      for (int e = 0; e < 4; ++e) {
        const int o0 = base + e, o1 = base + (e + 1) % 4;
        const int i0 = base + 4 + e, i1 = base + 4 + (e + 1) % 4;
        mesh.faces.emplace_back(o0, o1, i1);
        mesh.faces.emplace_back(o0, i1, i0);
      }
      mesh.faces.emplace_back(base + 8, base + 9, base + 10);
      mesh.faces.emplace_back(base + 8, base + 10, base + 11);
    }
  }
  return mesh;
}

}  // namespace stereocell::cubes
