// Middlebury stereo scenes in the four layouts of the public datasets, as
// one type: left/right images, ground-truth disparity, the evaluation mask
// and the disparity range to search.
//
// | layout   | images                 | ground truth                    | mask
// (255 = scored)        |
// |----------|------------------------|---------------------------------|----------------------------|
// | eval3    | im0.png im1.png        | disp0GT.pfm (px, +inf unknown)  |
// mask0nocc.png == 255       | | 2006     | view1.png view5.png    | disp1.png
// / 3, 0 unknown        | every known pixel          | | 2003     | imL.png
// imR.png        | disp2.png / 4, 0 unknown        | *_mask_nonocc.bmp | | 2001
// | imL.png imR.png        | truedisp.pgm / 16 (Tsukuba) or  | nonocc.png or |
// |          |                        | disp2.pgm / 8 (Venus)           |
// *_mask_nonocc.bmp          |
//
// Range: eval3's calib.txt ndisp rounded up to a multiple of 16; otherwise
// the smallest multiple of 16 above the largest ground-truth disparity.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace stereocell::eval {

struct StereoScene {
  std::string name;     // folder name, e.g. "Teddy"
  std::string layout;   // "eval3", "2006", "2003", "2001"
  cv::Mat left, right;  // CV_8UC3 BGR
  cv::Mat truth;        // CV_32FC1 px; NaN where unknown
  cv::Mat mask;         // CV_8UC1, 255 where scored
  int num_disparities = 0;
  // From calib.txt (eval3 only; 0 elsewhere): Z = f B / (d + doffs).
  double focal_px = 0, baseline_mm = 0, doffs_px = 0;
};

// The layout of a scene folder, or "" if it is none of the four.
std::string SceneLayout(const std::string& dir);

// Loads a scene; throws InvalidInput naming the file at fault.
StereoScene LoadScene(const std::string& dir);

// Scene folders at `root` or anywhere below it, sorted.
std::vector<std::string> FindScenes(const std::string& root);

}  // namespace stereocell::eval
