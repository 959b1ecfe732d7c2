#include "stereocell/io/middlebury_calib.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <sstream>

namespace stereocell::io {
namespace {

std::string Trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

double ParseNumber(const std::string& value,
                   const std::string& key,
                   const std::string& name) {
  std::istringstream s(value);
  double v = 0;
  std::string rest;
  if (!(s >> v) || (s >> rest)) {
    throw InvalidInput::InFile(
        name, "key '" + key + "' = '" + value + "' is not a number");
  }
  return v;
}

cv::Matx33d ParseMatrix(std::string value,
                        const std::string& key,
                        const std::string& name) {
  if (value.size() < 2 || value.front() != '[' || value.back() != ']') {
    throw InvalidInput::InFile(
        name, "key '" + key + "' is not a bracketed 3x3 matrix");
  }
  value = value.substr(1, value.size() - 2);
  std::replace(value.begin(), value.end(), ';', ' ');
  std::istringstream s(value);
  cv::Matx33d m;
  for (int i = 0; i < 9; ++i) {
    if (!(s >> m.val[i])) {
      throw InvalidInput::InFile(name,
                                 "key '" + key + "' has fewer than 9 numbers");
    }
  }
  std::string rest;
  if (s >> rest) {
    throw InvalidInput::InFile(name,
                               "key '" + key + "' has more than 9 numbers");
  }
  return m;
}

}  // namespace

MiddleburyCalib ParseMiddleburyCalib(const std::string& text,
                                     const std::string& name) {
  std::map<std::string, std::string> values;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    line = Trim(line);
    if (line.empty() || line[0] == '#') continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) {
      throw InvalidInput::InFile(
          name, "line '" + line + "' is not of the form key=value");
    }
    values[Trim(line.substr(0, eq))] = Trim(line.substr(eq + 1));
  }
  auto require = [&](const std::string& key) -> const std::string& {
    const auto it = values.find(key);
    if (it == values.end()) {
      throw InvalidInput::InFile(name, "missing key '" + key + "'");
    }
    return it->second;
  };
  MiddleburyCalib calib;
  calib.cam0 = ParseMatrix(require("cam0"), "cam0", name);
  calib.cam1 = ParseMatrix(require("cam1"), "cam1", name);
  calib.baseline_mm = ParseNumber(require("baseline"), "baseline", name);
  calib.width = static_cast<int>(ParseNumber(require("width"), "width", name));
  calib.height =
      static_cast<int>(ParseNumber(require("height"), "height", name));
  calib.doffs_px = values.count("doffs")
                       ? ParseNumber(values["doffs"], "doffs", name)
                       : calib.cam1(0, 2) - calib.cam0(0, 2);
  if (values.count("ndisp")) {
    calib.ndisp = static_cast<int>(ParseNumber(values["ndisp"], "ndisp", name));
  }
  if (values.count("vmin"))
    calib.vmin = ParseNumber(values["vmin"], "vmin", name);
  if (values.count("vmax"))
    calib.vmax = ParseNumber(values["vmax"], "vmax", name);
  if (!(calib.cam0(0, 0) > 0) || !(calib.cam1(0, 0) > 0)) {
    throw InvalidInput::InFile(name, "focal length must be positive");
  }
  if (!(calib.baseline_mm > 0)) {
    throw InvalidInput::InFile(name, "baseline must be positive");
  }
  if (calib.width <= 0 || calib.height <= 0) {
    throw InvalidInput::InFile(name, "width and height must be positive");
  }
  return calib;
}

MiddleburyCalib ReadMiddleburyCalib(const std::string& path) {
  return ParseMiddleburyCalib(ReadFile(path), path);
}

StereoRig MiddleburyRig(const MiddleburyCalib& calib) {
  StereoRig rig;
  rig.source = "middlebury calib.txt";
  rig.image_size = {calib.width, calib.height};
  rig.left.camera_matrix = calib.cam0;
  rig.right.camera_matrix = calib.cam1;
  rig.left.distortion = cv::Mat::zeros(1, 5, CV_64F);
  rig.right.distortion = cv::Mat::zeros(1, 5, CV_64F);
  rig.right_from_left_translation_mm = {-calib.baseline_mm, 0, 0};
  rig.has_rectification = true;
  Rectification& r = rig.rectification;
  const double f = calib.cam0(0, 0);
  const double cx0 = calib.cam0(0, 2), cy = calib.cam0(1, 2);
  const double cx1 = cx0 + calib.doffs_px;
  r.projection_left = cv::Matx34d(f, 0, cx0, 0, 0, f, cy, 0, 0, 0, 1, 0);
  r.projection_right =
      cv::Matx34d(f, 0, cx1, -f * calib.baseline_mm, 0, f, cy, 0, 0, 0, 1, 0);
  const double tx = -calib.baseline_mm;
  r.disparity_to_depth = cv::Matx44d(1,
                                     0,
                                     0,
                                     -cx0,  //
                                     0,
                                     1,
                                     0,
                                     -cy,  //
                                     0,
                                     0,
                                     0,
                                     f,  //
                                     0,
                                     0,
                                     -1.0 / tx,
                                     (cx0 - cx1) / tx);
  r.valid_roi_left = r.valid_roi_right = {0, 0, calib.width, calib.height};
  return rig;
}

}  // namespace stereocell::io
