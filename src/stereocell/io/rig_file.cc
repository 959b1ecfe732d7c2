#include "stereocell/io/rig_file.h"

#include "stereocell/core/error.h"
#include "stereocell/io/middlebury_calib.h"
#include "stereocell/io/rig_yaml.h"

#include <filesystem>

namespace stereocell::io {

StereoRig ReadAnyRig(const std::string& path) {
  if (std::filesystem::path(path).extension() == ".txt") {
    const StereoRig rig = MiddleburyRig(ReadMiddleburyCalib(path));
    std::string error;
    if (!rig.Check(&error)) throw InvalidInput::InFile(path, error);
    return rig;
  }
  return ReadRigYaml(path);
}

}  // namespace stereocell::io
