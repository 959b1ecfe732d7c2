#include "stereocell/eval/middlebury_dataset.h"

#include "stereocell/core/error.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/middlebury_calib.h"
#include "stereocell/io/pfm.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace stereocell::eval {
namespace fs = std::filesystem;
namespace {

bool Has(const std::string& dir, const char* name) {
  return fs::exists(fs::path(dir) / name);
}

// The first file in `dir` whose name ends with `suffix`.
std::string FindEnding(const std::string& dir, const std::string& suffix) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() >= suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      found.push_back(e.path().string());
    }
  }
  std::sort(found.begin(), found.end());
  return found.empty() ? "" : found.front();
}

// An 8-bit disparity image divided by `scale`; 0 = unknown.
cv::Mat ScaledTruth(const std::string& path, double scale) {
  const cv::Mat raw = io::ReadImage(path, io::ImageMode::kGray);
  cv::Mat truth(raw.size(), CV_32F);
  for (int y = 0; y < raw.rows; ++y)
    for (int x = 0; x < raw.cols; ++x) {
      const uchar v = raw.at<uchar>(y, x);
      truth.at<float>(y, x) = v == 0 ? NAN : static_cast<float>(v / scale);
    }
  return truth;
}

cv::Mat MaskFrom(const std::string& path, const cv::Mat& truth) {
  cv::Mat mask = io::ReadImage(path, io::ImageMode::kGray) == 255;
  if (mask.size() != truth.size()) {
    throw InvalidInput::InFile(path, "mask size differs from the ground truth");
  }
  return mask;
}

cv::Mat KnownMask(const cv::Mat& truth) {
  cv::Mat mask(truth.size(), CV_8U);
  for (int y = 0; y < truth.rows; ++y)
    for (int x = 0; x < truth.cols; ++x) {
      mask.at<uchar>(y, x) = std::isfinite(truth.at<float>(y, x)) ? 255 : 0;
    }
  return mask;
}

int RangeAbove(const cv::Mat& truth) {
  double max_d = 0;
  for (int y = 0; y < truth.rows; ++y)
    for (int x = 0; x < truth.cols; ++x) {
      const float d = truth.at<float>(y, x);
      if (std::isfinite(d)) max_d = std::max<double>(max_d, d);
    }
  return 16 * (static_cast<int>(std::floor(max_d / 16)) + 1);
}

}  // namespace

std::string SceneLayout(const std::string& dir) {
  if (Has(dir, "im0.png") && Has(dir, "disp0GT.pfm")) return "eval3";
  if (Has(dir, "view1.png") && Has(dir, "disp1.png")) return "2006";
  if (Has(dir, "imL.png") && Has(dir, "disp2.png")) return "2003";
  if (Has(dir, "imL.png") &&
      (Has(dir, "truedisp.pgm") || Has(dir, "disp2.pgm"))) {
    return "2001";
  }
  return "";
}

StereoScene LoadScene(const std::string& dir) {
  StereoScene scene;
  scene.name = fs::path(dir).filename().string();
  scene.layout = SceneLayout(dir);
  const std::string d = dir + "/";
  if (scene.layout == "eval3") {
    scene.left = io::ReadImage(d + "im0.png");
    scene.right = io::ReadImage(d + "im1.png");
    scene.truth = io::ReadPfm(d + "disp0GT.pfm");
    for (int y = 0; y < scene.truth.rows; ++y)
      for (int x = 0; x < scene.truth.cols; ++x) {
        float& v = scene.truth.at<float>(y, x);
        if (!std::isfinite(v)) v = NAN;
      }
    scene.mask = MaskFrom(d + "mask0nocc.png", scene.truth);
    const io::MiddleburyCalib calib = io::ReadMiddleburyCalib(d + "calib.txt");
    scene.num_disparities = 16 * ((std::max(1, calib.ndisp) + 15) / 16);
    scene.focal_px = calib.cam0(0, 0);
    scene.baseline_mm = calib.baseline_mm;
    scene.doffs_px = calib.doffs_px;
  } else if (scene.layout == "2006") {
    scene.left = io::ReadImage(d + "view1.png");
    scene.right = io::ReadImage(d + "view5.png");
    scene.truth = ScaledTruth(d + "disp1.png", 3.0);
    scene.mask = KnownMask(scene.truth);
    scene.num_disparities = RangeAbove(scene.truth);
  } else if (scene.layout == "2003" || scene.layout == "2001") {
    scene.left = io::ReadImage(d + "imL.png");
    scene.right = io::ReadImage(d + "imR.png");
    if (scene.layout == "2003") {
      scene.truth = ScaledTruth(d + "disp2.png", 4.0);
    } else if (Has(dir, "truedisp.pgm")) {
      scene.truth = ScaledTruth(d + "truedisp.pgm", 16.0);
    } else {
      scene.truth = ScaledTruth(d + "disp2.pgm", 8.0);
    }
    std::string mask = Has(dir, "nonocc.png")
                           ? d + "nonocc.png"
                           : FindEnding(dir, "_mask_nonocc.bmp");
    scene.mask =
        mask.empty() ? KnownMask(scene.truth) : MaskFrom(mask, scene.truth);
    scene.num_disparities = RangeAbove(scene.truth);
  } else {
    throw InvalidInput::InFile(dir,
                               "not a Middlebury scene folder (no "
                               "im0.png+disp0GT.pfm, view1.png+disp1.png "
                               "or imL.png+disp2.png/truedisp.pgm)");
  }
  if (scene.left.size() != scene.truth.size() ||
      scene.right.size() != scene.left.size()) {
    throw InvalidInput::InFile(dir, "images and ground truth differ in size");
  }
  // Unknown truth is never scored.
  scene.mask.setTo(0, KnownMask(scene.truth) == 0);
  return scene;
}

std::vector<std::string> FindScenes(const std::string& root) {
  std::vector<std::string> scenes;
  if (!fs::is_directory(root)) {
    throw InvalidInput::InFile(root, "is not a folder");
  }
  if (!SceneLayout(root).empty()) return {root};
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_directory() && !SceneLayout(e.path().string()).empty()) {
      scenes.push_back(e.path().string());
    }
  }
  std::sort(scenes.begin(), scenes.end());
  return scenes;
}

}  // namespace stereocell::eval
