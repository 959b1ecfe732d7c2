// The cube model of a cleaned cloud (table frame, z up, the table at
// z = 0) for cube-shaped modular robots: the cells of a lattice of
// cube_mm cubes that the robots fill. Heightmap mode (the default) fills
// each column from the table up to the highest point seen in it, which is
// what a rig looking down honestly sees; occupancy mode keeps only the
// cells the points fall in (the observed surfaces).
#pragma once

#include "stereocell/core/point_set.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace stereocell::cubes {

enum class CubeMode { kHeightmap, kOccupancy };

struct CubeModelOptions {
  double cube_mm = 10;
  CubeMode mode = CubeMode::kHeightmap;
  int min_points = 1;     // points a cell (occupancy) or a column needs
  int max_cubes = 0;      // 0 = no limit; else the cube size grows until met
  double coarsen = 1.25;  // the factor of each growth
  // Occupancy mode: fills the cells that surfaces close in (that no path
  // of empty cells joins to the outside; the table closes the bottom).
  bool fill_interior = false;
  bool Check(std::string* error) const;
};

struct CubeModel {
  double cube_mm = 10;
  cv::Vec3d origin_mm{0, 0, 0};  // the lattice corner of cell (0, 0, 0)
  cv::Vec3i dims{0, 0, 0};
  std::vector<cv::Vec3i> cubes;  // (i, j, k), k = 0 on the table
  // The centre of cell (i, j, k), mm, table frame.
  cv::Point3d Centre(const cv::Vec3i& c) const;
};

struct CubeSummary {
  double requested_cube_mm = 0;  // before coarsening
  int coarsenings = 0;
  int interior_cubes = 0;          // added by fill_interior
  std::size_t points = 0;          // above the table, used
  double points_inside_share = 0;  // of those, inside a cube
  double chamfer_mm = 0;           // cube centres <-> points, symmetric mean
};

// Throws InvalidInput when no point stands half a cube above the table.
// Its fidelity to the cloud is MeasureFidelity's (after any repair).
CubeModel BuildCubeModel(const PointSet& table_cloud,
                         const CubeModelOptions& options,
                         CubeSummary* summary = nullptr);

struct CubeFidelity {
  std::size_t points = 0;          // above the table by half a cube or more
  double points_inside_share = 0;  // of those, inside a cube
  double chamfer_mm = 0;           // cube centres <-> points, symmetric mean
};

// How well `model` covers the points of `table_cloud` it was made from.
CubeFidelity MeasureFidelity(const CubeModel& model,
                             const PointSet& table_cloud);

// cubes.json: {"cube_mm", "origin_mm", "dims", "cubes": [[i, j, k], ...]}.
nlohmann::json CubeModelJson(const CubeModel& model);
// The inverse; throws InvalidInput naming `name`.
CubeModel CubeModelFromJson(const nlohmann::json& j, const std::string& name);

// The cube centres (MeshLab .xyz, what the assembly simulation reads).
PointSet CubeCentres(const CubeModel& model);

}  // namespace stereocell::cubes
