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

// One published layout: its own file names, how its truth is encoded, and
// the masks that may come with it (the first found is used; none: every
// pixel with known truth is scored).
struct Layout {
  const char* name;
  const char* left;
  const char* right;
  const char* truth;
  // 8-bit truth: value / scale; 0 = pfm (px, inf unknown); -1 = the scale
  // from the image size (full_size_px / width or height, see below).
  double scale;
  std::vector<const char*> masks;
  const char* calib = nullptr;  // required when set
};

// In the 2003 and 2005/2006 sets an 8-bit disparity image holds the
// full-size disparity: value / (full size / this size). 2003: 1800 px wide
// (half 900, quarter 450); 2005/2006: 1110 px high (half 555, third 370).
double SizeScale(const std::string& layout, cv::Size size) {
  const double ratio =
      layout == "2003" ? 1800.0 / size.width : 1110.0 / size.height;
  return std::max(1.0, std::round(ratio));
}

// 2001 and 2003 share im2.ppm / disp2.pgm; 2003's images are 1800x1500 or a
// half or quarter of that, no 2001 scene is.
bool Is2003Size(cv::Size size) {
  for (int k : {1, 2, 4}) {
    if (size == cv::Size(1800 / k, 1500 / k)) return true;
  }
  return false;
}

const std::vector<Layout>& Layouts() {
  static const std::vector<Layout> layouts = {
      // MiddEval3 (2014 scenes, evaluation release).
      {"eval3",
       "im0.png",
       "im1.png",
       "disp0GT.pfm",
       0,
       {"mask0nocc.png"},
       "calib.txt"},
      // 2014 full datasets (Adirondack-perfect etc.).
      {"2014",
       "im0.png",
       "im1.png",
       "disp0.pfm",
       0,
       {"mask0nocc.png"},
       "calib.txt"},
      // 2005 and 2006: views 0-6, ground truth for views 1 and 5.
      {"2006", "view1.png", "view5.png", "disp1.png", -1, {}},
      // 2003 Cones and Teddy: the PNG (quarter size) and PPM releases, and
      // the imL/imR copies of the evaluation page.
      {"2003",
       "imL.png",
       "imR.png",
       "disp2.png",
       -1,
       {"nonocc.png", "*_mask_nonocc.bmp"}},
      {"2003",
       "im2.png",
       "im6.png",
       "disp2.png",
       -1,
       {"nonocc.png", "*_mask_nonocc.bmp"}},
      {"2003",
       "im2.ppm",
       "im6.ppm",
       "disp2.pgm",
       -1,
       {"nonocc.png", "*_mask_nonocc.bmp"}},
      // 2001: Venus, Sawtooth, Bull, Poster, Barn1, Barn2 (views 2 and 6,
      // disparity x 8), Tsukuba (views col3 and col4, x 16), Map (x 8), and
      // the evaluation page's copies.
      {"2001",
       "imL.png",
       "imR.png",
       "truedisp.pgm",
       16,
       {"nonocc.png", "*_mask_nonocc.bmp"}},
      {"2001",
       "imL.png",
       "imR.png",
       "disp2.pgm",
       8,
       {"nonocc.png", "*_mask_nonocc.bmp"}},
      {"2001",
       "im2.ppm",
       "im6.ppm",
       "disp2.pgm",
       8,
       {"nonocc.png", "*_mask_nonocc.bmp"}},
      {"2001",
       "scene1.row3.col3.ppm",
       "scene1.row3.col4.ppm",
       "truedisp.row3.col3.pgm",
       16,
       {"nonocc.png", "*_mask_nonocc.bmp"}},
      {"2001",
       "im0.pgm",
       "im1.pgm",
       "disp0.pgm",
       8,
       {"nonocc.png", "*_mask_nonocc.bmp"}},
  };
  return layouts;
}

std::vector<std::string> RequiredFiles(const Layout& layout) {
  std::vector<std::string> files = {layout.left, layout.right, layout.truth};
  if (layout.calib) files.emplace_back(layout.calib);
  return files;
}

bool HasAll(const std::string& dir, const Layout& layout) {
  for (const auto& f : RequiredFiles(layout)) {
    if (!Has(dir, f.c_str())) return false;
  }
  return true;
}

// The size of an image file; 0x0 when unreadable.
cv::Size ImageSize(const std::string& path) {
  try {
    return io::ReadImage(path, io::ImageMode::kGray).size();
  } catch (const Error&) {
    return {};  // LoadScene names the file when it reads it
  }
}

// False for the 2001 or 2003 im2.ppm layout when the image's size is the
// other set's.
bool SizeFits(const std::string& dir, const Layout& layout) {
  if (std::string(layout.left) != "im2.ppm" || !Has(dir, "im2.ppm")) {
    return true;
  }
  const bool is_2003 = Is2003Size(ImageSize(dir + "/im2.ppm"));
  return is_2003 == (std::string(layout.name) == "2003");
}

// The layout a folder holds, if any.
const Layout* FindLayout(const std::string& dir) {
  for (const Layout& layout : Layouts()) {
    if (HasAll(dir, layout) && SizeFits(dir, layout)) return &layout;
  }
  return nullptr;
}

// What a folder misses of the layout it holds the most files of ("has 2
// of the 2001 layout's files but not disp2.pgm"); "" when it holds none.
std::string Missing(const std::string& dir) {
  const Layout* best = nullptr;
  int best_present = 0;
  for (const Layout& layout : Layouts()) {
    if (!SizeFits(dir, layout)) continue;
    int present = 0;
    for (const auto& f : RequiredFiles(layout)) present += Has(dir, f.c_str());
    if (present > best_present) best = &layout, best_present = present;
  }
  if (!best) return "";
  std::string missing;
  for (const auto& f : RequiredFiles(*best)) {
    if (Has(dir, f.c_str())) continue;
    missing += (missing.empty() ? "" : ", ") + f;
  }
  return "has " + std::to_string(best_present) + " of the " + best->name +
         " layout's files but not " + missing;
}

}  // namespace

std::string SceneLayout(const std::string& dir) {
  const Layout* layout = FindLayout(dir);
  return layout ? layout->name : "";
}

StereoScene LoadScene(const std::string& dir) {
  StereoScene scene;
  scene.name = fs::path(dir).filename().string();
  const Layout* layout = FindLayout(dir);
  if (!layout) {
    const std::string missing = Missing(dir);
    throw InvalidInput::InFile(
        dir,
        "not a Middlebury scene folder" +
            (missing.empty() ? std::string(" (no file of any layout: see "
                                           "docs/FILES.md)")
                             : " (" + missing + ")"));
  }
  scene.layout = layout->name;
  const std::string d = dir + "/";
  scene.left = io::ReadImage(d + layout->left);
  scene.right = io::ReadImage(d + layout->right);
  if (layout->scale == 0) {
    scene.truth = io::ReadPfm(d + layout->truth);
    for (int y = 0; y < scene.truth.rows; ++y)
      for (int x = 0; x < scene.truth.cols; ++x) {
        float& v = scene.truth.at<float>(y, x);
        if (!std::isfinite(v)) v = NAN;
      }
  } else {
    const double scale = layout->scale > 0
                             ? layout->scale
                             : SizeScale(scene.layout, scene.left.size());
    scene.truth = ScaledTruth(d + layout->truth, scale);
  }
  scene.mask = KnownMask(scene.truth);
  for (const char* mask : layout->masks) {
    const std::string name(mask);
    const std::string path = name.rfind("*", 0) == 0
                                 ? FindEnding(dir, name.substr(1))
                                 : (Has(dir, mask) ? d + name : "");
    if (!path.empty()) {
      scene.mask = MaskFrom(path, scene.truth);
      break;
    }
  }
  if (layout->calib) {
    const io::MiddleburyCalib calib =
        io::ReadMiddleburyCalib(d + layout->calib);
    scene.num_disparities = 16 * ((std::max(1, calib.ndisp) + 15) / 16);
    scene.focal_px = calib.cam0(0, 0);
    scene.baseline_mm = calib.baseline_mm;
    scene.doffs_px = calib.doffs_px;
  } else {
    scene.num_disparities = RangeAbove(scene.truth);
  }
  if (scene.left.size() != scene.truth.size() ||
      scene.right.size() != scene.left.size()) {
    throw InvalidInput::InFile(dir, "images and ground truth differ in size");
  }
  // Unknown truth is never scored.
  scene.mask.setTo(0, KnownMask(scene.truth) == 0);
  return scene;
}

std::vector<std::string> FindIncompleteScenes(const std::string& root) {
  std::vector<std::string> out;
  auto look = [&](const std::string& dir) {
    if (FindLayout(dir)) return;
    const std::string missing = Missing(dir);
    if (!missing.empty()) out.push_back(dir + " " + missing);
  };
  if (!fs::is_directory(root)) return out;
  look(root);
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_directory()) look(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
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
