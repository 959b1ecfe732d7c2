#include "stereocell/cloud/clean.h"

#include "stereocell/cloud/outlier_filters.h"
#include "stereocell/cloud/voxel_grid.h"
#include "stereocell/core/error.h"
#include "stereocell/core/options.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>

namespace stereocell::cloud {
namespace {

// The distinct points of `c` (exact coordinates) and, for every point, the
// index of its distinct representative. Open3D's k-d tree neighbour search
// does not end in reasonable time on many identical points (200 000
// points at two positions: over a minute), nor would a grid cell holding
// them all, so the outlier filters run on the distinct points and a
// point's copies share its verdict.
struct Distinct {
  PointSet points;
  std::vector<uint32_t> of;  // per input point
};

Distinct DistinctPoints(const PointSet& c) {
  Distinct d;
  d.points.frame = c.frame;
  d.of.resize(c.size());
  std::size_t capacity = 1024;
  constexpr uint64_t kEmpty = ~uint64_t{0};
  struct Entry {
    uint64_t xy = kEmpty;
    uint32_t z = 0, index = 0;
  };
  std::vector<Entry> table(capacity);
  auto hash = [](uint64_t m) {
    m = (m ^ (m >> 30)) * 0xBF58476D1CE4E5B9ULL;
    m = (m ^ (m >> 27)) * 0x94D049BB133111EBULL;
    return m ^ (m >> 31);
  };
  auto slot = [&](std::vector<Entry>& t, uint64_t xy, uint32_t z) {
    std::size_t h =
        hash(xy ^ (static_cast<uint64_t>(z) * 0x9E3779B97F4A7C15ULL)) &
        (t.size() - 1);
    while (t[h].xy != kEmpty && !(t[h].xy == xy && t[h].z == z)) {
      h = (h + 1) & (t.size() - 1);
    }
    return h;
  };
  for (std::size_t i = 0; i < c.size(); ++i) {
    uint32_t bx, by, bz;
    std::memcpy(&bx, &c.points[i].x, 4);
    std::memcpy(&by, &c.points[i].y, 4);
    std::memcpy(&bz, &c.points[i].z, 4);
    const uint64_t xy = (static_cast<uint64_t>(bx) << 32) | by;
    std::size_t h = slot(table, xy, bz);
    if (table[h].xy == kEmpty) {
      table[h] = {xy, bz, static_cast<uint32_t>(d.points.size())};
      d.points.points.push_back(c.points[i]);
      if (c.has_colours()) d.points.colours.push_back(c.colours[i]);
      if (2 * d.points.size() > capacity) {
        std::vector<Entry> bigger(capacity * 2);
        for (const Entry& e : table) {
          if (e.xy != kEmpty) bigger[slot(bigger, e.xy, e.z)] = e;
        }
        table.swap(bigger);
        capacity *= 2;
        h = slot(table, xy, bz);
      }
    }
    d.of[i] = table[h].index;
  }
  return d;
}

// Keeps the points whose distinct representative is in `kept` (indices of
// d.points).
std::vector<std::size_t> KeptPoints(const Distinct& d,
                                    const std::vector<std::size_t>& kept) {
  std::vector<char> keep(d.points.size(), 0);
  for (std::size_t k : kept) keep[k] = 1;
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < d.of.size(); ++i) {
    if (keep[d.of[i]]) out.push_back(i);
  }
  return out;
}

PointSet Select(const PointSet& c, const std::vector<std::size_t>& keep) {
  PointSet out;
  out.frame = c.frame;
  out.points.reserve(keep.size());
  for (std::size_t i : keep) {
    out.points.push_back(c.points[i]);
    if (c.has_colours()) out.colours.push_back(c.colours[i]);
  }
  return out;
}

}  // namespace

bool CleanOptions::Check(std::string* error) const {
  if (voxel_mm < 0) {
    return ViolatedConstraint(
        error, "CleanOptions", "voxel_mm", voxel_mm, "voxel_mm >= 0 (0 = off)");
  }
  if (outlier_neighbours < 0 || outlier_neighbours == 1) {
    return ViolatedConstraint(error,
                              "CleanOptions",
                              "outlier_neighbours",
                              outlier_neighbours,
                              "0 (off) or >= 2 (the point itself counts as "
                              "one of its neighbours)");
  }
  if (!(outlier_std_ratio > 0)) {
    return ViolatedConstraint(error,
                              "CleanOptions",
                              "outlier_std_ratio",
                              outlier_std_ratio,
                              "outlier_std_ratio > 0");
  }
  if (remove_walls < 0) {
    return ViolatedConstraint(error,
                              "CleanOptions",
                              "remove_walls",
                              remove_walls,
                              "remove_walls >= 0");
  }
  if (radius_min_points < 0 || !(radius_mm > 0)) {
    return ViolatedConstraint(error,
                              "CleanOptions",
                              "radius_min_points",
                              radius_min_points,
                              "radius_min_points >= 0 and radius_mm > 0");
  }
  if ((remove_table || frame == CleanFrame::kTable) && !fit_table &&
      !given_table) {
    return ViolatedConstraint(error,
                              "CleanOptions",
                              "fit_table",
                              fit_table,
                              "the table plane is needed to remove the table "
                              "or to use the table frame");
  }
  if (crop) {
    const cv::Vec6d& b = *crop;
    if (!(b[0] < b[3] && b[1] < b[4] && b[2] < b[5])) {
      return ViolatedConstraint(
          error, "CleanOptions", "crop", b[0], "x0 < x1, y0 < y1, z0 < z1");
    }
  }
  return table.Check(error);
}

CleanResult Clean(const PointSet& input, const CleanOptions& o) {
  CheckOptionsOrThrow(o);
  if (input.size() == 0) throw InvalidInput("the cloud has no points");
  {
    cv::Point3f lo = input.points[0], hi = input.points[0];
    for (const auto& p : input.points) {
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    }
    if (!(std::isfinite(lo.x) && std::isfinite(hi.x) && std::isfinite(lo.y) &&
          std::isfinite(hi.y) && std::isfinite(lo.z) && std::isfinite(hi.z))) {
      throw InvalidInput("the cloud has non-finite coordinates");
    }
    if (lo == hi) {
      throw InvalidInput("all " + std::to_string(input.size()) +
                         " points of the cloud are the same point");
    }
  }
  CleanResult result;
  // result.cloud holds the current cloud once a step has run; before, the
  // input is read in place (a copy of a 1.2 M point frame costs 5 ms).
  bool started = false;
  bool distinct = false;  // the current cloud has no repeated point
  auto current = [&]() -> const PointSet& {
    return started ? result.cloud : input;
  };
  auto own = [&] {  // before a step that changes result.cloud in place
    if (!started) result.cloud = input;
    started = true;
  };
  auto step = [&](const std::string& name, auto&& run) {
    CleanStep s;
    s.name = name;
    s.points_in = current().size();
    const auto t0 = std::chrono::steady_clock::now();
    run();
    s.ms = std::chrono::duration<double, std::milli>(
               std::chrono::steady_clock::now() - t0)
               .count();
    s.points_out = current().size();
    result.steps.push_back(s);
    if (current().size() == 0) {
      throw InvalidInput("the step '" + name + "' left no point");
    }
  };
  if (o.voxel_mm > 0) {
    step("voxel downsample", [&] {
      result.cloud = VoxelDownsample(current(), o.voxel_mm);
      started = true;
      distinct = true;  // one mean per cell: no two alike
    });
  }
  // Runs an outlier filter (points -> kept indices) on the distinct points
  // of the current cloud; a point's copies share its verdict.
  auto filter = [&](auto&& inliers_of) {
    if (distinct) {
      result.cloud = Select(current(), inliers_of(current().points));
    } else {
      const Distinct d = DistinctPoints(current());
      result.cloud =
          Select(current(), KeptPoints(d, inliers_of(d.points.points)));
    }
    started = true;
  };
  if (o.outlier_neighbours > 0) {
    step("statistical outlier removal", [&] {
      filter([&](const std::vector<cv::Point3f>& points) {
        return StatisticalOutlierInliers(
            points, o.outlier_neighbours, o.outlier_std_ratio);
      });
    });
  }
  if (o.radius_min_points > 0) {
    step("radius outlier removal", [&] {
      filter([&](const std::vector<cv::Point3f>& points) {
        return RadiusOutlierInliers(points, o.radius_min_points, o.radius_mm);
      });
    });
  }
  if (o.given_table) {
    result.table = o.given_table;
  } else if (o.fit_table) {
    step("table plane",
         [&] { result.table = FitTablePlane(current(), o.table); });
  }
  if (o.remove_walls > 0) {
    step("remove walls", [&] {
      own();
      for (int k = 0; k < o.remove_walls; ++k) {
        const std::optional<Plane> wall = FitWallPlane(result.cloud, o.table);
        if (!wall) break;
        std::vector<std::size_t> keep;
        for (std::size_t i = 0; i < result.cloud.size(); ++i) {
          if (std::abs(wall->SignedDistance(result.cloud.points[i])) >
              o.table.distance_mm) {
            keep.push_back(i);
          }
        }
        result.walls.push_back(*wall);
        result.cloud = Select(result.cloud, keep);
        if (result.cloud.size() == 0) break;
      }
    });
  }
  if (o.remove_table) {
    step("remove table", [&] {
      own();
      std::vector<std::size_t> keep;
      for (std::size_t i = 0; i < result.cloud.size(); ++i) {
        // Keep what stands above the band (towards the cameras).
        if (result.table->SignedDistance(result.cloud.points[i]) >
            o.table.distance_mm) {
          keep.push_back(i);
        }
      }
      result.cloud = Select(result.cloud, keep);
    });
  }
  if (o.frame != CleanFrame::kCamera) {
    step(o.frame == CleanFrame::kTable ? "table frame" : "minimum corner", [&] {
      own();
      if (o.frame == CleanFrame::kTable && o.given_frame) {
        result.rotation = o.given_frame->first;
        result.translation_mm = o.given_frame->second;
      } else if (o.frame == CleanFrame::kTable) {
        TableFrameOf(*result.table, &result.rotation, &result.translation_mm);
      }
      for (auto& p : result.cloud.points) {
        const cv::Vec3d q =
            result.rotation * cv::Vec3d(p.x, p.y, p.z) + result.translation_mm;
        p = cv::Point3f(static_cast<float>(q[0]),
                        static_cast<float>(q[1]),
                        static_cast<float>(q[2]));
      }
      cv::Point3f lo = result.cloud.points[0];
      for (const auto& p : result.cloud.points) {
        lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
      }
      const bool corner = o.frame == CleanFrame::kMinCorner;
      // Table frame: z stays as is (the table is z = 0).
      const cv::Vec3d shift =
          corner ? cv::Vec3d(-lo.x, -lo.y, -lo.z) : cv::Vec3d(0, 0, 0);
      for (auto& p : result.cloud.points) {
        p.x += static_cast<float>(shift[0]);
        p.y += static_cast<float>(shift[1]);
        p.z += static_cast<float>(shift[2]);
      }
      result.translation_mm += shift;
      result.cloud.frame =
          o.frame == CleanFrame::kTable ? "table" : "min_corner";
    });
  }
  if (o.crop) {
    step("crop", [&] {
      own();
      const cv::Vec6d& b = *o.crop;
      std::vector<std::size_t> keep;
      for (std::size_t i = 0; i < result.cloud.size(); ++i) {
        const cv::Point3f& p = result.cloud.points[i];
        if (p.x >= b[0] && p.x <= b[3] && p.y >= b[1] && p.y <= b[4] &&
            p.z >= b[2] && p.z <= b[5]) {
          keep.push_back(i);
        }
      }
      result.cloud = Select(result.cloud, keep);
    });
  }
  own();
  return result;
}

nlohmann::json CleanResultJson(const CleanResult& result,
                               const std::string& input_frame) {
  nlohmann::json steps = nlohmann::json::array();
  for (const auto& s : result.steps) {
    steps.push_back({{"step", s.name},
                     {"points_in", s.points_in},
                     {"points_out", s.points_out},
                     {"ms", s.ms}});
  }
  nlohmann::json table = nullptr;
  if (result.table) {
    const Plane& p = *result.table;
    table = {{"normal", {p.normal[0], p.normal[1], p.normal[2]}},
             {"offset_mm", p.offset_mm},
             {"inliers", p.inliers},
             {"rms_mm", p.rms_mm},
             {"frame", input_frame}};
  }
  nlohmann::json walls = nlohmann::json::array();
  for (const auto& w : result.walls) {
    walls.push_back({{"normal", {w.normal[0], w.normal[1], w.normal[2]}},
                     {"offset_mm", w.offset_mm},
                     {"inliers", w.inliers}});
  }
  const cv::Matx33d& r = result.rotation;
  const cv::Vec3d& t = result.translation_mm;
  return {{"steps", steps},
          {"table_plane", table},
          {"walls", walls},
          {"frame", result.cloud.frame},
          {"final_from_input",
           {{"rotation",
             {{r(0, 0), r(0, 1), r(0, 2)},
              {r(1, 0), r(1, 1), r(1, 2)},
              {r(2, 0), r(2, 1), r(2, 2)}}},
            {"translation_mm", {t[0], t[1], t[2]}}}}};
}

}  // namespace stereocell::cloud
