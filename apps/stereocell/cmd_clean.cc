#include "apps/stereocell/cmd_clean.h"

#include "stereocell/cloud/clean.h"
#include "stereocell/core/error.h"
#include "stereocell/core/options.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/point_cloud_file.h"
#include "stereocell/objects/table_plane.h"

#include "apps/stereocell/cli_common.h"
#include <cstdio>
#include <memory>
#include <sstream>

namespace stereocell::cli {
namespace {

struct CleanArgs {
  std::string input;
  std::string out = "clean.ply";
  bool ascii = false;
  cloud::CleanOptions options;
  std::string frame = "table";
  std::string crop;  // x0,y0,z0,x1,y1,z1
  bool no_table = false;
  std::string table;  // table.yaml from 'stereocell table'
  CommonFlags common;
};

cv::Vec6d ParseBox(const std::string& text) {
  std::stringstream s(text);
  cv::Vec6d box;
  std::string item;
  int n = 0;
  while (std::getline(s, item, ',')) {
    if (n == 6) break;
    char* end = nullptr;
    box[n] = std::strtod(item.c_str(), &end);
    if (end == item.c_str() || *end != '\0') n = 7;
    ++n;
  }
  if (n != 6) {
    throw InvalidConfiguration("--crop '" + text +
                               "': six numbers x0,y0,z0,x1,y1,z1 in mm");
  }
  return box;
}

void RunClean(CleanArgs args) {
  ApplyCommonFlags(args.common);
  const io::CloudFormat format = io::CloudFormatFor(args.out, args.ascii);
  cloud::CleanOptions& o = args.options;
  o.frame = args.frame == "table"    ? cloud::CleanFrame::kTable
            : args.frame == "camera" ? cloud::CleanFrame::kCamera
                                     : cloud::CleanFrame::kMinCorner;
  if (args.no_table) o.fit_table = false;
  if (!args.table.empty()) {
    const objects::TablePlane t = objects::ReadTableFile(args.table, nullptr);
    o.given_table = t.plane;
    o.given_frame = t.frame;
  }
  if (!args.crop.empty()) o.crop = ParseBox(args.crop);
  CheckOptionsOrThrow(o);
  std::vector<std::string> inputs = {args.input};
  if (!args.table.empty()) inputs.push_back(args.table);
  io::OutputSet outputs(inputs);
  outputs.Add(args.out);
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);

  std::size_t dropped = 0;
  const PointSet input = io::ReadPointSet(args.input, &dropped);
  cloud::CleanResult result;
  try {
    result = cloud::Clean(input, o);
  } catch (const InvalidInput& e) {
    throw InvalidInput::InFile(args.input, e.what());
  } catch (const NotConverged& e) {
    // No table in the cloud (or too few points on it) is the input's
    // fault here, exit 3; the chain instead falls back to the camera frame.
    throw InvalidInput::InFile(args.input, e.what());
  }
  std::size_t written = 0;
  outputs.Write(args.out, [&](const std::string& temp) {
    written = io::WritePointSet(temp, result.cloud, format);
  });
  std::string text;
  char line[256];
  std::snprintf(line,
                sizeof(line),
                "read %zu points%s\n",
                input.size(),
                dropped > 0 ? (" (" + std::to_string(dropped) +
                               " with non-finite coordinates dropped)")
                                  .c_str()
                            : "");
  text += line;
  for (const auto& s : result.steps) {
    std::snprintf(line,
                  sizeof(line),
                  "  %-28s %9zu -> %9zu points %8.1f ms\n",
                  s.name.c_str(),
                  s.points_in,
                  s.points_out,
                  s.ms);
    text += line;
  }
  if (result.table) {
    const cloud::Plane& p = *result.table;
    std::snprintf(line,
                  sizeof(line),
                  "table plane: %.1f mm from the camera, normal (%.4f, %.4f, "
                  "%.4f), %zu points within %.1f mm (rms %.2f mm)\n",
                  p.offset_mm,
                  p.normal[0],
                  p.normal[1],
                  p.normal[2],
                  p.inliers,
                  o.table.distance_mm,
                  p.rms_mm);
    text += line;
  }
  for (const auto& w : result.walls) {
    std::snprintf(line,
                  sizeof(line),
                  "wall removed: %.1f mm from the camera, normal (%.3f, %.3f, "
                  "%.3f), %zu points\n",
                  w.offset_mm,
                  w.normal[0],
                  w.normal[1],
                  w.normal[2],
                  w.inliers);
    text += line;
  }
  std::snprintf(line,
                sizeof(line),
                "%zu points in the %s frame (mm)",
                written,
                result.cloud.frame.c_str());
  text += line;
  if (!args.common.json_path.empty()) {
    nlohmann::json json = cloud::CleanResultJson(result, input.frame);
    json["input"] = args.input;
    json["cloud"] = args.out;
    json["points_in"] = input.size();
    json["points_out"] = written;
    json["non_finite_dropped"] = dropped;
    WriteJson(&outputs, args.common.json_path, json);
  }
  CommitAndReport(&outputs);
  Say(args.common, text);
}

}  // namespace

void SetupClean(CLI::App* app) {
  auto args = std::make_shared<CleanArgs>();
  CLI::App* cmd = app->add_subcommand(
      "clean",
      "Clean a cloud: voxel downsample, outliers, the table plane, remove "
      "the table, the table frame (z up) or min corner at 0, crop");
  cmd->add_option("cloud", args->input, "Cloud file (.ply, .xyz, .pcd)")
      ->required();
  cmd->add_option("-o,--out", args->out, "Cleaned cloud (.ply, .xyz, .pcd)")
      ->capture_default_str();
  cmd->add_flag("--ascii", args->ascii, "ASCII PLY or PCD");
  cmd->add_option("--voxel-mm",
                  args->options.voxel_mm,
                  "Voxel downsampling cell (0 = off)")
      ->capture_default_str();
  cmd->add_option("--outlier-neighbours",
                  args->options.outlier_neighbours,
                  "Statistical outlier removal: neighbours (0 = off)")
      ->capture_default_str();
  cmd->add_option("--outlier-std",
                  args->options.outlier_std_ratio,
                  "Statistical outlier removal: std ratio")
      ->capture_default_str();
  cmd->add_option("--radius-points",
                  args->options.radius_min_points,
                  "Radius outlier removal: least neighbours (0 = off)")
      ->capture_default_str();
  cmd->add_option("--radius-mm",
                  args->options.radius_mm,
                  "Radius outlier removal: radius")
      ->capture_default_str();
  cmd->add_option("--table-band-mm",
                  args->options.table.distance_mm,
                  "Table plane: inlier band (+-)")
      ->capture_default_str();
  cmd->add_option("--table-tilt-deg",
                  args->options.table.max_tilt_deg,
                  "Table plane: largest angle between its normal and the "
                  "optical axis (walls, parallel to the axis, are never "
                  "taken)")
      ->capture_default_str();
  cmd->add_option("--remove-walls",
                  args->options.remove_walls,
                  "Remove up to this many walls (planes parallel to the "
                  "optical axis)")
      ->capture_default_str();
  cmd->add_flag("--remove-table",
                args->options.remove_table,
                "Keep only what stands above the table");
  cmd->add_option("--table",
                  args->table,
                  "The table registered with 'stereocell table' (table.yaml): "
                  "its plane instead of a fitted one, its board's frame for "
                  "--frame table");
  cmd->add_flag("--no-table",
                args->no_table,
                "Do not look for the table (needs --frame camera or "
                "min-corner)");
  cmd->add_option("--frame",
                  args->frame,
                  "Output frame: table (z up, origin under the left camera), "
                  "camera (as given) or min-corner (every axis from 0)")
      ->capture_default_str()
      ->check(CLI::IsMember({"table", "camera", "min-corner"}));
  cmd->add_option(
      "--crop", args->crop, "Keep x0,y0,z0,x1,y1,z1 (mm, in the output frame)");
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunClean(*args); });
}

}  // namespace stereocell::cli
