#include "stereocell/pipeline/chain.h"

#include "stereocell/cloud/plane_fit.h"
#include "stereocell/cloud/point_cloud.h"
#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/core/progress.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/pfm.h"
#include "stereocell/io/point_cloud_file.h"
#include "stereocell/pipeline/artifacts.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/stereo/disparity.h"
#include "stereocell/stereo/matcher.h"

#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <functional>
#include <optional>

namespace stereocell::pipeline {

cloud::CleanOptions ChainOptions::DefaultClean() {
  cloud::CleanOptions c;
  c.voxel_mm = 2;
  c.outlier_neighbours = 20;
  c.outlier_std_ratio = 2.0;
  c.fit_table = true;
  c.frame = cloud::CleanFrame::kTable;
  return c;
}

bool ChainOptions::Check(std::string* error) const {
  return objects.Check(error) && clean.Check(error) && cubes.Check(error) &&
         repair.Check(error) && assembly.Check(error);
}

nlohmann::json ChainResult::RunJson() const {
  nlohmann::json stages_json = nlohmann::json::array();
  for (const auto& s : stages) {
    stages_json.push_back({{"stage", s.name},
                           {"status", s.status},
                           {"note", s.note},
                           {"ms", s.ms},
                           {"summary", s.summary},
                           {"outputs", s.outputs}});
  }
  return {{"stages", stages_json},
          {"total_ms", total_ms},
          {"units", "mm"},
          {"frames",
           {{"camera", "left rectified camera: x right, y down, z ahead"},
            {"table",
             "z up, origin on the table under the left camera centre, x "
             "along the camera's x"}}}};
}

namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// The stage's files: registered in `outputs` and listed in its report.
struct Files {
  io::OutputSet* outputs;
  const std::string& dir;
  StageReport* report;
  // Registers and writes dir/name (nothing without outputs).
  void Write(const std::string& name,
             const std::function<void(const std::string&)>& write) {
    if (outputs == nullptr) return;
    const std::string path = dir + "/" + name;
    outputs->Add(path);
    report->outputs.push_back(path);
    outputs->Write(path, write);
  }
  void Image(const std::string& name, const cv::Mat& m) {
    Write(name, [&](const std::string& t) { io::WriteImage(t, m); });
  }
  void Json(const std::string& name, const nlohmann::json& j) {
    if (outputs == nullptr) return;
    const std::string path = dir + "/" + name;
    outputs->Add(path);
    report->outputs.push_back(path);
    WriteJsonFile(outputs, path, j);
  }
};

}  // namespace

ChainResult RunChain(const cv::Mat& left_in,
                     const cv::Mat& right_in,
                     const StereoRig& rig_in,
                     const ChainOptions& o,
                     const std::string& dir,
                     io::OutputSet* outputs,
                     const std::string& left_name) {
  CheckOptionsOrThrow(o);
  const auto start = Clock::now();
  ChainResult result;
  result.stages.reserve(8);
  auto begin = [&](const std::string& name) -> StageReport& {
    result.stages.push_back({});
    result.stages.back().name = name;
    return result.stages.back();
  };
  Progress progress("running the chain", 8, o.quiet);
  const StereoRig rig = rig_in.has_rectification
                            ? rig_in
                            : rectify::WithRectification({}, rig_in);

  // 1. Rectify.
  cv::Mat left = left_in, right = right_in;
  {
    StageReport& r = begin("rectify");
    Files files{outputs, dir, &r};
    auto t = Clock::now();
    if (o.rectified) {
      r.status = "skipped";
      r.note = "the pair is rectified already";
      // Kept in the folder all the same: the viewer matches them again.
      files.Image("rectified/left_rect.png", left);
      files.Image("rectified/right_rect.png", right);
    } else {
      rectify::CheckPairSize(rig.image_size, left, right, left_name, left_name);
      const rectify::RectifiedPair rect = rectify::RectifyPair(
          rectify::BuildRectifyMaps(rig), left, right, left_name, left_name);
      left = rect.left;
      right = rect.right;
      r.ms = MsSince(t);
      files.Image("rectified/left_rect.png", left);
      files.Image("rectified/right_rect.png", right);
    }
    r.summary = {{"size", {left.cols, left.rows}}};
    progress.Step();
  }

  // 2. Disparity over the range the stage can produce: above the table
  // plane when the pair shows one (measured here once, for the clean and
  // objects stages too), else from the stage distance.
  cv::Mat disparity;
  std::string table_note;
  const auto table_start = Clock::now();
  const std::optional<objects::TablePlane> table = objects::MeasureTable(
      left, right, rig, o.objects, left_name, &table_note);
  const double table_ms = MsSince(table_start);
  {
    StageReport& r = begin("disparity");
    Files files{outputs, dir, &r};
    const auto range = objects::StageDisparityRange(
        rig, o.objects, left.cols, left_name, table ? &*table : nullptr);
    const stereo::MatcherSpec spec =
        objects::StageMatcherSpec(o.objects, range);
    auto t = Clock::now();
    disparity = objects::ComputeStageDisparity(left, right, spec);
    r.ms = MsSince(t);
    result.disparity = disparity;
    const double valid =
        static_cast<double>(cv::countNonZero(disparity == disparity));
    r.summary = {{"matcher", spec.name},
                 {"min_disparity", spec.range.min_disparity},
                 {"num_disparities", spec.range.num_disparities},
                 {"coverage_pct", 100 * valid / disparity.total()},
                 {"table_ms", table_ms}};
    if (table) {
      r.summary["table"] = objects::TablePlaneJson(*table);
    } else if (!table_note.empty()) {
      r.summary["table_note"] = table_note;
    }
    files.Write("disparity.pfm",
                [&](const std::string& p) { io::WritePfm(p, disparity); });
    files.Image(
        "disparity.png",
        stereo::ColourizeDisparity(
            disparity, spec.range.min_disparity + spec.range.num_disparities));
    progress.Step();
  }

  // 3. The metric cloud, left rectified frame, mm.
  PointSet points;
  {
    StageReport& r = begin("cloud");
    Files files{outputs, dir, &r};
    auto t = Clock::now();
    points = cloud::Flatten(cloud::Reproject(
        disparity, rig.rectification.disparity_to_depth, left));
    r.ms = MsSince(t);
    r.summary = {{"points", points.size()}, {"frame", points.frame}};
    files.Write("cloud.ply", [&](const std::string& p) {
      io::WritePointSet(p, points, io::CloudFormat::kPlyBinary);
    });
    if (points.points.empty()) {
      r.status = "empty";
      r.note = "the matcher measured no point";
    }
    progress.Step();
  }

  // 4. Clean, into the table frame. Without a table the stage distance,
  // along the left camera's axis, stands for it.
  std::optional<PointSet> table_cloud;
  {
    StageReport& r = begin("clean");
    Files files{outputs, dir, &r};
    auto t = Clock::now();
    if (points.points.empty()) {
      r.status = "skipped";
      r.note = "no cloud";
    } else {
      cloud::CleanResult c;
      bool assumed = false;
      try {
        cloud::CleanOptions clean = o.clean;
        if (table && table->method == "board") {
          // A registered table: its plane and its board's frame.
          clean.given_table = table->plane;
          clean.given_frame = table->frame;
        }
        c = cloud::Clean(points, clean);
      } catch (const NotConverged& e) {
        const double d = o.objects.stage_distance_mm;
        cloud::CleanOptions camera = o.clean;
        camera.fit_table = false;
        camera.frame = cloud::CleanFrame::kCamera;
        c = cloud::Clean(points, camera);
        r.note = std::string("no table plane in the cloud (") + e.what() + ")";
        if ((table || d > 0) && o.clean.frame == cloud::CleanFrame::kTable) {
          // The plane of the pair (a plain table the matcher barely
          // measured), else the stage distance along the camera's axis.
          cloud::Plane plane;
          const cv::Vec3d down =
              rig.rectification.rect_left_from_left * cv::Vec3d(0, 0, 1);
          plane.normal = -down;
          plane.offset_mm = d;
          if (table) plane = table->plane;
          cv::Matx33d rot;
          cv::Vec3d shift;
          cloud::TableFrameOf(plane, &rot, &shift);
          for (auto& p : c.cloud.points) {
            const cv::Vec3d q = rot * cv::Vec3d(p.x, p.y, p.z) + shift;
            p = cv::Point3f(static_cast<float>(q[0]),
                            static_cast<float>(q[1]),
                            static_cast<float>(q[2]));
          }
          c.cloud.frame = "table";
          c.table = plane;
          assumed = true;
          r.note += table
                        ? "; the table is the plane of the " + table->method
                        : "; the table is taken at the stage distance, " +
                              std::to_string(static_cast<int>(std::lround(d))) +
                              " mm along the left camera's axis";
        } else {
          r.status = "empty";
          r.note +=
              "; the cloud stays in the camera frame (give "
              "--stage-distance-mm for a table frame)";
        }
      } catch (const InvalidInput& e) {
        r.status = "empty";
        r.note = e.what();
      }
      r.ms = MsSince(t);
      if (r.status == "ok") {
        r.summary = {{"points", c.cloud.size()},
                     {"frame", c.cloud.frame},
                     {"steps", cloud::CleanResultJson(c, "")["steps"]},
                     {"table_assumed", assumed}};
        if (c.table) {
          r.summary["table_plane"] = {
              {"normal",
               {c.table->normal[0], c.table->normal[1], c.table->normal[2]}},
              {"offset_mm", c.table->offset_mm}};
        }
        files.Write("clean.ply", [&](const std::string& p) {
          io::WritePointSet(p, c.cloud, io::CloudFormat::kPlyBinary);
        });
        if (c.cloud.frame == "table") table_cloud = std::move(c.cloud);
      }
    }
    progress.Step();
  }

  // 5. Objects, on the same disparity.
  std::optional<nlohmann::json> objects_json;
  {
    StageReport& r = begin("objects");
    Files files{outputs, dir, &r};
    objects::StagePipelineOptions opts = o.objects;
    opts.disparity = disparity;
    if (table) opts.table = table;
    opts.quiet = true;
    auto t = Clock::now();
    try {
      const objects::StagePipelineResult found =
          objects::FindStageObjects(left, right, rig, opts, left_name);
      r.ms = MsSince(t);
      nlohmann::json j = objects::StagePipelineJson(found, rig);
      r.summary = {{"objects", found.objects.objects.size()},
                   {"unmatched_left", found.objects.unmatched_left.size()},
                   {"unmatched_right", found.objects.unmatched_right.size()},
                   {"stage_distance_mm", found.objects.reference.offset_mm}};
      if (found.objects.objects.empty()) {
        r.status = "empty";
        r.note = "no object found on the stage";
      }
      files.Json("objects.json", j);
      const auto [lo, ro] = objects::DrawStageOverlays(left, right, found);
      files.Image("objects_left.png", lo);
      files.Image("objects_right.png", ro);
      objects_json = j;
      result.objects = std::move(j);
    } catch (const InvalidInput& e) {
      r.ms = MsSince(t);
      r.status = "skipped";
      r.note = e.what();
    }
    progress.Step();
  }

  // 6. The stage model and the pick list.
  {
    StageReport& r = begin("scene");
    if (!objects_json) {
      r.status = "skipped";
      r.note = "no objects stage";
    } else {
      auto t = Clock::now();
      const SceneCounts counts = WriteSceneFiles(outputs,
                                                 dir,
                                                 *objects_json,
                                                 dir + "/objects.json",
                                                 cv::Matx44d::eye(),
                                                 false,
                                                 2.0,
                                                 10.0);
      r.ms = MsSince(t);
      if (outputs != nullptr) r.outputs = SceneFilePaths(dir);
      r.summary = {{"objects", counts.objects},
                   {"mesh_triangles", counts.mesh_triangles},
                   {"points", counts.points}};
    }
    progress.Step();
  }

  // 7. The cube model, repaired.
  std::optional<cubes::CubeModel> model;
  {
    StageReport& r = begin("cubes");
    if (!table_cloud) {
      r.status = "skipped";
      r.note = "no cloud in the table frame";
    } else {
      auto t = Clock::now();
      try {
        cubes::CubeSummary voxels;
        cubes::CubeModel m =
            cubes::BuildCubeModel(*table_cloud, o.cubes, &voxels);
        cubes::RepairSummary repair;
        if (o.repair_enabled) m = cubes::RepairCubeModel(m, o.repair, &repair);
        const cubes::CubeFidelity fidelity =
            cubes::MeasureFidelity(m, *table_cloud);
        r.ms = MsSince(t);
        const nlohmann::json j =
            CubesJson(m,
                      o.cubes.mode == cubes::CubeMode::kOccupancy ? "occupancy"
                                                                  : "heightmap",
                      voxels,
                      repair,
                      fidelity,
                      o.repair.rule);
        r.summary = {{"cubes", m.cubes.size()},
                     {"cube_mm", m.cube_mm},
                     {"dims", {m.dims[0], m.dims[1], m.dims[2]}},
                     {"repair", j.at("repair")},
                     {"fidelity", j.at("fidelity")}};
        WriteCubeFiles(outputs, dir + "/cubes.json", m, j);
        if (outputs != nullptr) r.outputs = CubeFilePaths(dir + "/cubes.json");
        result.cubes = m;
        model = std::move(m);
      } catch (const InvalidInput& e) {
        r.ms = MsSince(t);
        r.status = "empty";
        r.note = e.what();
      }
    }
    progress.Step();
  }

  // 8. The assembly plan.
  {
    StageReport& r = begin("assemble");
    if (!model) {
      r.status = "skipped";
      r.note = "no cube model";
    } else {
      auto t = Clock::now();
      try {
        cubes::AssemblyOptions a = o.assembly;
        a.quiet = true;
        const cubes::AssemblyPlan plan = cubes::PlanAssembly(*model, a);
        r.ms = MsSince(t);
        const cubes::AssemblyStats& s = plan.stats;
        r.summary = cubes::AssemblyStatsJson(s);
        WritePlanFiles(outputs, dir + "/plan.json", *model, plan);
        if (outputs != nullptr) r.outputs = PlanFilePaths(dir + "/plan.json");
        result.plan_stats = s;
      } catch (const Error& e) {
        r.ms = MsSince(t);
        r.status = "empty";
        r.note = e.what();
      }
    }
    progress.Step();
  }
  progress.Done();
  result.total_ms = MsSince(start);
  return result;
}

}  // namespace stereocell::pipeline
