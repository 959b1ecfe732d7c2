#include "apps/stereocell/cmd_eval_folder.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/objects/stage_pipeline.h"
#include "stereocell/rectify/rectification.h"

#include <opencv2/imgproc.hpp>

#include "apps/stereocell/cli_common.h"
#include "apps/stereocell/stereo_input.h"
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

namespace stereocell::cli {
namespace {

namespace fs = std::filesystem;

struct FolderArgs {
  std::string folder, rig;
  bool rectified = false;
  StageFlags stage;
  MatcherFlags matcher;
  std::string out = "eval";
  int sheet_width = 1600;
  CommonFlags common;
};

struct ScenePair {
  std::string name, left, right;
};

bool IsImage(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), ::tolower);
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".ppm" ||
         e == ".pgm" || e == ".bmp" || e == ".tif" || e == ".tiff";
}

// The pairs of a folder and its subfolders (one level): an image whose
// name holds "left" (the last one) beside the same name with "right".
// A pair alone in its subfolder is named after the subfolder, else after
// its file name without "left".
std::vector<ScenePair> FindPairs(const std::string& folder) {
  std::vector<fs::path> dirs = {folder};
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    if (e.is_directory()) dirs.push_back(e.path());
  }
  std::vector<ScenePair> out;
  for (const fs::path& d : dirs) {
    std::vector<ScenePair> here;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      if (!e.is_regular_file() || !IsImage(e.path())) continue;
      const std::string name = e.path().filename().string();
      const std::size_t at = name.rfind("left");
      if (at == std::string::npos) continue;
      std::string other = name;
      other.replace(at, 4, "right");
      const fs::path right = d / other;
      if (!fs::exists(right)) continue;
      std::string scene = name.substr(0, at) + name.substr(at + 4);
      scene = fs::path(scene).stem().string();
      while (!scene.empty() && (scene.back() == '_' || scene.back() == '-')) {
        scene.pop_back();
      }
      here.push_back({scene, e.path().string(), right.string()});
    }
    if (here.size() == 1 && d != fs::path(folder)) {
      here[0].name = d.filename().string();
    }
    out.insert(out.end(), here.begin(), here.end());
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.name < b.name;
  });
  return out;
}

struct SceneRow {
  std::string name, error, classes;
  std::size_t objects = 0;
  double tallest_mm = NAN, table_mm = NAN, ms = 0;
  std::string method;
  cv::Mat overlay;
};

// Tiles of the left overlays, each labelled with its scene and what was
// found there, `width` px wide in all.
cv::Mat ContactSheet(const std::vector<SceneRow>& rows, int width) {
  const int columns = std::max(1, std::min(4, static_cast<int>(rows.size())));
  const int tile_w = width / columns;
  int tile_h = tile_w * 3 / 4;
  for (const SceneRow& r : rows) {
    if (!r.overlay.empty()) {
      tile_h = tile_w * r.overlay.rows / r.overlay.cols;
      break;
    }
  }
  const int lines = static_cast<int>((rows.size() + columns - 1) / columns);
  cv::Mat sheet(
      lines * tile_h, columns * tile_w, CV_8UC3, cv::Scalar(40, 40, 40));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const SceneRow& r = rows[i];
    const cv::Rect cell(static_cast<int>(i % columns) * tile_w,
                        static_cast<int>(i / columns) * tile_h,
                        tile_w,
                        tile_h);
    if (!r.overlay.empty()) {
      cv::Mat tile;
      cv::resize(r.overlay, tile, cell.size(), 0, 0, cv::INTER_AREA);
      if (tile.channels() == 1) cv::cvtColor(tile, tile, cv::COLOR_GRAY2BGR);
      tile.copyTo(sheet(cell));
    }
    char text[160];
    if (r.error.empty()) {
      std::snprintf(text,
                    sizeof text,
                    "%s: %zu, tallest %.0f mm",
                    r.name.c_str(),
                    r.objects,
                    r.tallest_mm);
    } else {
      std::snprintf(text, sizeof text, "%s: error", r.name.c_str());
    }
    for (const auto& [colour, thick] :
         {std::pair{cv::Scalar(0, 0, 0), 3},
          std::pair{cv::Scalar(255, 255, 255), 1}}) {
      cv::putText(sheet,
                  text,
                  cell.tl() + cv::Point(6, 18),
                  cv::FONT_HERSHEY_SIMPLEX,
                  0.5,
                  colour,
                  thick);
    }
    cv::rectangle(sheet, cell, cv::Scalar(90, 90, 90), 1);
  }
  return sheet;
}

std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

void RunEvalFolder(const FolderArgs& args) {
  ApplyCommonFlags(args.common);
  if (!fs::is_directory(args.folder)) {
    throw InvalidInput("'" + args.folder + "' is not a folder");
  }
  const std::vector<ScenePair> pairs = FindPairs(args.folder);
  if (pairs.empty()) {
    throw InvalidInput("'" + args.folder +
                       "' holds no pair (an image named *left* beside the "
                       "same name with right, in it or a folder below)");
  }
  std::vector<std::string> inputs = {args.rig};
  for (const std::string* f : {&args.stage.table_plane, &args.stage.table}) {
    if (!f->empty()) inputs.push_back(*f);
  }
  for (const ScenePair& p : pairs) {
    inputs.push_back(p.left);
    inputs.push_back(p.right);
  }
  io::OutputSet outputs(inputs);
  const std::string table_path = args.out + "/objects.md";
  const std::string json_path = args.out + "/summary.json";
  const std::string sheet_path = args.out + "/contact_sheet.png";
  for (const std::string& p : {table_path, json_path, sheet_path}) {
    outputs.Add(p);
  }
  if (!args.common.json_path.empty()) outputs.Add(args.common.json_path);
  StereoRig rig = io::ReadAnyRig(args.rig);
  if (!rig.has_rectification) rig = rectify::WithRectification({}, rig);
  const objects::StagePipelineOptions options =
      StageOptionsFromFlags(args.stage, args.matcher, rig);
  Progress progress("scenes", pairs.size(), args.common.quiet);
  std::vector<SceneRow> rows;
  nlohmann::json scenes = nlohmann::json::array();
  for (const ScenePair& p : pairs) {
    SceneRow row;
    row.name = p.name;
    const std::string dir = args.out + "/" + p.name;
    const auto t = std::chrono::steady_clock::now();
    try {
      const StereoPair pair =
          ReadStereoPair(p.left, p.right, args.rig, args.rectified);
      const objects::StagePipelineResult r = objects::FindStageObjects(
          pair.left, pair.right, rig, options, p.left);
      row.ms = std::chrono::duration<double, std::milli>(
                   std::chrono::steady_clock::now() - t)
                   .count();
      nlohmann::json j = objects::StagePipelineJson(r, rig);
      j["left_image"] = p.left;
      j["right_image"] = p.right;
      row.objects = r.objects.objects.size();
      std::vector<std::string> classes;
      for (const auto& o : r.objects.objects) {
        classes.push_back(objects::ShapeClassName(o.shape));
        row.tallest_mm = std::isfinite(row.tallest_mm)
                             ? std::max(row.tallest_mm, o.height_mm)
                             : o.height_mm;
      }
      std::ostringstream c;
      for (std::size_t k = 0; k < classes.size(); ++k) {
        c << (k ? ", " : "") << classes[k];
      }
      row.classes = c.str();
      if (r.table) {
        row.table_mm = r.table->distance_mm;
        row.method = r.table->method;
      }
      row.overlay = objects::DrawStageOverlays(pair.left, pair.right, r).first;
      outputs.Add(dir + "/objects.json");
      outputs.Add(dir + "/objects_left.png");
      WriteJson(&outputs, dir + "/objects.json", j);
      outputs.Write(dir + "/objects_left.png", [&](const std::string& f) {
        io::WriteImage(f, row.overlay);
      });
    } catch (const Error& e) {
      // One scene that cannot be read or measured is a row, not the end.
      row.error = e.what();
      row.ms = std::chrono::duration<double, std::milli>(
                   std::chrono::steady_clock::now() - t)
                   .count();
    }
    scenes.push_back(
        {{"scene", row.name},
         {"left", p.left},
         {"right", p.right},
         {"objects", row.objects},
         {"classes", row.classes},
         {"tallest_mm",
          std::isfinite(row.tallest_mm) ? nlohmann::json(row.tallest_mm)
                                        : nlohmann::json()},
         {"table_distance_mm",
          std::isfinite(row.table_mm) ? nlohmann::json(row.table_mm)
                                      : nlohmann::json()},
         {"table_method", row.method},
         {"ms", row.ms},
         {"error", row.error}});
    rows.push_back(std::move(row));
    progress.Step();
  }
  progress.Done();
  // The table, and the spread of the table's distance over the scenes
  // (one rig over one table: an honest bound on the plane's error).
  std::vector<double> distances, times;
  for (const SceneRow& r : rows) {
    if (std::isfinite(r.table_mm)) distances.push_back(r.table_mm);
    times.push_back(r.ms);
  }
  std::sort(distances.begin(), distances.end());
  std::sort(times.begin(), times.end());
  std::ostringstream md;
  md << "| scene | objects | classes | tallest mm | table mm | plane | ms |\n"
     << "|---|---|---|---|---|---|---|\n";
  for (const SceneRow& r : rows) {
    md << "| " << r.name << " | "
       << (r.error.empty() ? std::to_string(r.objects) : "error") << " | "
       << (r.error.empty() ? r.classes : r.error) << " | "
       << Fixed(r.tallest_mm, 1) << " | " << Fixed(r.table_mm, 1) << " | "
       << r.method << " | " << Fixed(r.ms, 0) << " |\n";
  }
  const double median_ms = times[times.size() / 2];
  nlohmann::json summary = {
      {"folder", args.folder}, {"scenes", scenes}, {"median_ms", median_ms}};
  if (!distances.empty()) {
    const double spread = distances.back() - distances.front();
    summary["table_distance_mm"] = {{"min", distances.front()},
                                    {"median", distances[distances.size() / 2]},
                                    {"max", distances.back()},
                                    {"spread", spread}};
    md << "\nTable distance at the image centre over " << distances.size()
       << " scenes: median " << Fixed(distances[distances.size() / 2], 1)
       << " mm, " << Fixed(distances.front(), 1) << " to "
       << Fixed(distances.back(), 1) << " (spread " << Fixed(spread, 1)
       << " mm). Median time " << Fixed(median_ms, 0) << " ms a scene.\n";
  }
  outputs.Write(table_path, [&](const std::string& f) {
    io::WriteFileAtomically(f, md.str());
  });
  WriteJson(&outputs, json_path, summary);
  outputs.Write(sheet_path, [&](const std::string& f) {
    io::WriteImage(f, ContactSheet(rows, args.sheet_width));
  });
  if (!args.common.json_path.empty()) {
    WriteJson(&outputs, args.common.json_path, summary);
  }
  CommitAndReport(&outputs);
  Say(args.common, md.str());
}

}  // namespace

void SetupEvalFolder(CLI::App* eval) {
  auto args = std::make_shared<FolderArgs>();
  CLI::App* cmd = eval->add_subcommand(
      "folder",
      "The objects of every pair in a folder (an image named *left* beside "
      "the same name with right, in it or one folder below): one table "
      "(scene, objects, classes, tallest, table distance, time), each "
      "scene's objects.json and overlay, and a contact sheet");
  cmd->add_option("folder", args->folder, "Folder of pairs")->required();
  cmd->add_option("--rig", args->rig, "Rig file (rig.yaml or calib.txt)")
      ->required();
  AddRectifiedFlag(cmd, &args->rectified);
  AddStageFlags(cmd, &args->stage);
  AddMatcherFlags(cmd, &args->matcher);
  cmd->add_option("-o,--out",
                  args->out,
                  "Output folder: objects.md, summary.json, contact_sheet.png "
                  "and a folder a scene")
      ->capture_default_str();
  cmd->add_option("--sheet-width", args->sheet_width, "Contact sheet width, px")
      ->capture_default_str()
      ->check(CLI::Range(200, 20000));
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunEvalFolder(*args); });
}

}  // namespace stereocell::cli
