#include "stereocell/cubes/cube_model.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"

#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/geometry/PointCloud.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

namespace stereocell::cubes {

bool CubeModelOptions::Check(std::string* error) const {
  if (!(cube_mm > 0)) {
    return ViolatedConstraint(
        error, "CubeModelOptions", "cube_mm", cube_mm, "cube_mm > 0");
  }
  if (min_points < 1) {
    return ViolatedConstraint(
        error, "CubeModelOptions", "min_points", min_points, "min_points >= 1");
  }
  if (max_cubes < 0) {
    return ViolatedConstraint(error,
                              "CubeModelOptions",
                              "max_cubes",
                              max_cubes,
                              "max_cubes >= 0 (0 = no limit)");
  }
  if (!(coarsen > 1)) {
    return ViolatedConstraint(
        error, "CubeModelOptions", "coarsen", coarsen, "coarsen > 1");
  }
  return true;
}

cv::Point3d CubeModel::Centre(const cv::Vec3i& c) const {
  return {origin_mm[0] + (c[0] + 0.5) * cube_mm,
          origin_mm[1] + (c[1] + 0.5) * cube_mm,
          origin_mm[2] + (c[2] + 0.5) * cube_mm};
}

namespace {

using Cell = std::tuple<int, int, int>;

// The points that stand above the table by `z_min` or more: the table's
// own points (its noise reaches a few mm) make no cube and would only
// dilute the fidelity figures.
std::vector<cv::Point3f> PointsAbove(const PointSet& cloud, double z_min) {
  std::vector<cv::Point3f> points;
  for (const auto& p : cloud.points) {
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
        p.z > z_min) {
      points.push_back(p);
    }
  }
  return points;
}

// Fills the empty cells of the model's box that no 6-connected path of
// empty cells joins to the box's outside (the table, below k = 0, is not
// a way out).
int FillInterior(CubeModel* m) {
  const cv::Vec3i n = m->dims + cv::Vec3i(2, 2, 1);  // a free rim, not below
  const auto at = [&](int i, int j, int k) {
    return (static_cast<std::size_t>(k) * (n[1]) + (j + 1)) * (n[0]) + (i + 1);
  };
  std::vector<char> state(static_cast<std::size_t>(n[0]) * n[1] * n[2], 0);
  for (const auto& c : m->cubes) state[at(c[0], c[1], c[2])] = 1;
  std::vector<cv::Vec3i> stack{{-1, -1, n[2] - 1}};
  state[at(-1, -1, n[2] - 1)] = 2;
  const cv::Vec3i steps[6] = {
      {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  while (!stack.empty()) {
    const cv::Vec3i p = stack.back();
    stack.pop_back();
    for (const auto& d : steps) {
      const cv::Vec3i q = p + d;
      if (q[0] < -1 || q[1] < -1 || q[2] < 0 || q[0] > n[0] - 2 ||
          q[1] > n[1] - 2 || q[2] > n[2] - 1) {
        continue;
      }
      char& s = state[at(q[0], q[1], q[2])];
      if (s != 0) continue;
      s = 2;
      stack.push_back(q);
    }
  }
  int filled = 0;
  for (int k = 0; k < m->dims[2]; ++k) {
    for (int j = 0; j < m->dims[1]; ++j) {
      for (int i = 0; i < m->dims[0]; ++i) {
        if (state[at(i, j, k)] == 0) {
          m->cubes.emplace_back(i, j, k);
          ++filled;
        }
      }
    }
  }
  std::sort(m->cubes.begin(), m->cubes.end(), [](auto& a, auto& b) {
    return std::tie(a[2], a[1], a[0]) < std::tie(b[2], b[1], b[0]);
  });
  return filled;
}

CubeModel Voxelize(const std::vector<cv::Point3f>& points,
                   double s,
                   const CubeModelOptions& o) {
  double x0 = points[0].x, y0 = points[0].y;
  for (const auto& p : points) {
    x0 = std::min<double>(x0, p.x);
    y0 = std::min<double>(y0, p.y);
  }
  CubeModel m;
  m.cube_mm = s;
  m.origin_mm = {std::floor(x0 / s) * s, std::floor(y0 / s) * s, 0};
  auto cell = [&](const cv::Point3f& p) {
    return Cell{static_cast<int>(std::floor((p.x - m.origin_mm[0]) / s)),
                static_cast<int>(std::floor((p.y - m.origin_mm[1]) / s)),
                static_cast<int>(std::floor(p.z / s))};
  };
  std::set<Cell> cubes;
  if (o.mode == CubeMode::kOccupancy) {
    std::map<Cell, int> count;
    for (const auto& p : points) ++count[cell(p)];
    for (const auto& [c, n] : count) {
      if (n >= o.min_points) cubes.insert(c);
    }
  } else {
    // Per column, its points' heights; the column stands to the top seen,
    // rounded to whole cubes (a top at 2.4 cubes is 2 cubes, at 2.6, 3).
    std::map<std::pair<int, int>, std::vector<float>> columns;
    for (const auto& p : points) {
      const auto [i, j, k] = cell(p);
      columns[{i, j}].push_back(p.z);
    }
    for (auto& [ij, z] : columns) {
      if (static_cast<int>(z.size()) < o.min_points) continue;
      // The top: the highest point but one in 20, against stray points.
      const std::size_t q = z.size() - 1 - z.size() / 20;
      std::nth_element(z.begin(), z.begin() + q, z.end());
      const int height = static_cast<int>(std::lround(z[q] / s));
      for (int k = 0; k < height; ++k) cubes.insert({ij.first, ij.second, k});
    }
  }
  for (const auto& [i, j, k] : cubes) {
    m.cubes.emplace_back(i, j, k);
    m.dims[0] = std::max(m.dims[0], i + 1);
    m.dims[1] = std::max(m.dims[1], j + 1);
    m.dims[2] = std::max(m.dims[2], k + 1);
  }
  return m;
}

}  // namespace

CubeModel BuildCubeModel(const PointSet& cloud,
                         const CubeModelOptions& o,
                         CubeSummary* summary) {
  CheckOptionsOrThrow(o);
  const std::vector<cv::Point3f> points = PointsAbove(cloud, 0.5 * o.cube_mm);
  if (points.empty()) {
    throw InvalidInput(
        "no point stands half a cube above the table: is the cloud in the "
        "table frame ('stereocell clean', the default frame)?");
  }
  double s = o.cube_mm;
  CubeModel m = Voxelize(points, s, o);
  int coarsenings = 0;
  while (o.max_cubes > 0 && static_cast<int>(m.cubes.size()) > o.max_cubes) {
    s *= o.coarsen;
    ++coarsenings;
    m = Voxelize(points, s, o);
  }
  int interior = 0;
  if (o.mode == CubeMode::kOccupancy && o.fill_interior) {
    interior = FillInterior(&m);
  }
  if (summary != nullptr) {
    summary->requested_cube_mm = o.cube_mm;
    summary->coarsenings = coarsenings;
    summary->interior_cubes = interior;
  }
  return m;
}

CubeFidelity MeasureFidelity(const CubeModel& m, const PointSet& cloud) {
  CubeFidelity f;
  const std::vector<cv::Point3f> points = PointsAbove(cloud, 0.5 * m.cube_mm);
  f.points = points.size();
  if (points.empty() || m.cubes.empty()) return f;
  const double s = m.cube_mm;
  std::set<Cell> occupied;
  for (const auto& c : m.cubes) occupied.insert({c[0], c[1], c[2]});
  std::size_t inside = 0;
  for (const auto& p : points) {
    inside += occupied.count(
        {static_cast<int>(std::floor((p.x - m.origin_mm[0]) / s)),
         static_cast<int>(std::floor((p.y - m.origin_mm[1]) / s)),
         static_cast<int>(std::floor(p.z / s))});
  }
  f.points_inside_share =
      static_cast<double>(inside) / static_cast<double>(points.size());
  // Symmetric Chamfer distance between the cube centres and the points.
  open3d::geometry::PointCloud pc, cc;
  for (const auto& p : points) pc.points_.emplace_back(p.x, p.y, p.z);
  for (const auto& c : m.cubes) {
    const cv::Point3d q = m.Centre(c);
    cc.points_.emplace_back(q.x, q.y, q.z);
  }
  const auto a = pc.ComputePointCloudDistance(cc);
  const auto b = cc.ComputePointCloudDistance(pc);
  double sa = 0, sb = 0;
  for (double d : a) sa += d;
  for (double d : b) sb += d;
  f.chamfer_mm = 0.5 * (sa / static_cast<double>(a.size()) +
                        sb / static_cast<double>(b.size()));
  return f;
}

nlohmann::json CubeModelJson(const CubeModel& m) {
  nlohmann::json cubes = nlohmann::json::array();
  for (const auto& c : m.cubes) cubes.push_back({c[0], c[1], c[2]});
  return {{"cube_mm", m.cube_mm},
          {"origin_mm", {m.origin_mm[0], m.origin_mm[1], m.origin_mm[2]}},
          {"dims", {m.dims[0], m.dims[1], m.dims[2]}},
          {"frame", "table"},
          {"cubes", cubes}};
}

CubeModel CubeModelFromJson(const nlohmann::json& j, const std::string& name) {
  CubeModel m;
  try {
    m.cube_mm = j.at("cube_mm").get<double>();
    for (int a = 0; a < 3; ++a) {
      m.origin_mm[a] = j.at("origin_mm").at(a).get<double>();
      m.dims[a] = j.at("dims").at(a).get<int>();
    }
    for (const auto& c : j.at("cubes")) {
      const cv::Vec3i v(
          c.at(0).get<int>(), c.at(1).get<int>(), c.at(2).get<int>());
      for (int a = 0; a < 3; ++a) {
        if (v[a] < 0 || v[a] >= m.dims[a]) {
          throw InvalidInput("a cube lies outside dims");
        }
      }
      m.cubes.push_back(v);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput("'" + name + "': not a cube model (" + e.what() + ")");
  } catch (const InvalidInput& e) {
    throw InvalidInput("'" + name + "': " + e.what());
  }
  if (!(m.cube_mm > 0)) {
    throw InvalidInput("'" + name + "': cube_mm must be positive");
  }
  return m;
}

PointSet CubeCentres(const CubeModel& m) {
  PointSet out;
  out.frame = "table";
  for (const auto& c : m.cubes) {
    const cv::Point3d q = m.Centre(c);
    out.points.emplace_back(static_cast<float>(q.x),
                            static_cast<float>(q.y),
                            static_cast<float>(q.z));
    const auto shade = static_cast<uchar>(std::min(255, 80 + 20 * c[2]));
    out.colours.emplace_back(shade, 120, 255 - shade);
  }
  return out;
}

}  // namespace stereocell::cubes
