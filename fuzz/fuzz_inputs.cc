#include "fuzz/fuzz_inputs.h"

#include "stereocell/core/error.h"
#include "stereocell/cubes/assembly.h"
#include "stereocell/cubes/cube_model.h"
#include "stereocell/io/json_file.h"
#include "stereocell/io/middlebury_calib.h"
#include "stereocell/io/pfm.h"
#include "stereocell/io/point_cloud_file.h"
#include "stereocell/io/rig_yaml.h"
#include "stereocell/stereo/matcher.h"

#include <nlohmann/json.hpp>

#include "apps/stereocell/viewer_api.h"
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace stereocell::fuzz {
namespace {

// A file of this process's own, rewritten for each input.
std::string WriteTemp(const std::string& ext,
                      const std::uint8_t* data,
                      std::size_t size) {
  static const std::string base = [] {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("stereocell-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    return (dir / "input").string();
  }();
  const std::string path = base + ext;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data),
            static_cast<std::streamsize>(size));
  return path;
}

std::string Text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace

const std::vector<std::string>& Targets() {
  static const std::vector<std::string> t = {"point_cloud",
                                             "pfm",
                                             "calib_txt",
                                             "rig_yaml",
                                             "json_config",
                                             "http_request"};
  return t;
}

void FuzzInput(const std::string& target,
               const std::uint8_t* data,
               std::size_t size) {
  try {
    if (target == "point_cloud") {
      // The first byte picks the format, the rest is the file.
      if (size == 0) return;
      static const char* ext[] = {".ply", ".pcd", ".xyz"};
      const std::string path = WriteTemp(ext[data[0] % 3], data + 1, size - 1);
      std::size_t dropped = 0;
      io::ReadPointSet(path, &dropped);
    } else if (target == "pfm") {
      io::ReadPfm(WriteTemp(".pfm", data, size));
    } else if (target == "calib_txt") {
      io::MiddleburyRig(
          io::ParseMiddleburyCalib(Text(data, size), "calib.txt"));
    } else if (target == "rig_yaml") {
      io::ReadRigYaml(WriteTemp(".yaml", data, size));
    } else if (target == "json_config") {
      const nlohmann::json j = io::ParseJson(Text(data, size), "config.json");
      try {
        stereo::MatcherSettings(stereo::MatcherSpecFromJson(j, "config"));
      } catch (const Error&) {
      }
      try {
        cubes::CubeModelFromJson(j, "cubes.json");
      } catch (const Error&) {
      }
      cubes::AssemblyPlanFromJson(j, "plan.json");
    } else if (target == "http_request") {
      const std::string text = Text(data, size);
      stereo::MatcherSpec spec;
      std::string error;
      cli::ParseDisparityRequest(text, &spec, &error);
      cli::InsideRunFolder(std::filesystem::temp_directory_path().string(),
                           text);
    }
  } catch (const Error&) {
    // A clean error: what bad input must give.
  }
}

}  // namespace stereocell::fuzz
