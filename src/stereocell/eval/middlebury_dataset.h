// Middlebury stereo scenes in every layout the datasets were published in
// (their own file names), as one type: left/right images, ground-truth
// disparity, the evaluation mask and the disparity range to search.
//
// layout  images                      ground truth (px)
// eval3   im0.png im1.png             disp0GT.pfm, mask0nocc.png, calib.txt
// 2014    im0.png im1.png             disp0.pfm, calib.txt
// 2006    view1.png view5.png         disp1.png / (1110 / height); 2005 too
// 2003    imL.png imR.png, im2.png    disp2.png or disp2.pgm / (1800 /
//         im6.png, im2.ppm im6.ppm    width)
// 2001    im2.ppm im6.ppm, imL.png    disp2.pgm / 8; Tsukuba truedisp.pgm
//         imR.png; Tsukuba            or truedisp.row3.col3.pgm / 16; Map
//         scene1.row3.col3/col4.ppm;  disp0.pgm / 8
//         Map im0.pgm im1.pgm
//
// 0 (or inf in a pfm) is unknown. Masks (255 = scored): mask0nocc.png,
// nonocc.png or *_mask_nonocc.bmp where present, else every known pixel.
// 2001 and 2003 share im2.ppm / disp2.pgm: 2003's images are 1800x1500,
// 900x750 or 450x375.
//
// Range: calib.txt's ndisp rounded up to a multiple of 16; otherwise the
// smallest multiple of 16 above the largest ground-truth disparity.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace stereocell::eval {

struct StereoScene {
  std::string name;     // folder name, e.g. "Teddy"
  std::string layout;   // "eval3", "2014", "2006", "2003", "2001"
  cv::Mat left, right;  // CV_8UC3 BGR
  cv::Mat truth;        // CV_32FC1 px; NaN where unknown
  cv::Mat mask;         // CV_8UC1, 255 where scored
  int num_disparities = 0;
  // From calib.txt (eval3 only; 0 elsewhere): Z = f B / (d + doffs).
  double focal_px = 0, baseline_mm = 0, doffs_px = 0;
};

// The layout of a scene folder, or "" if it holds none.
std::string SceneLayout(const std::string& dir);

// Loads a scene; throws InvalidInput naming the file at fault.
StereoScene LoadScene(const std::string& dir);

// Scene folders at `root` or anywhere below it, sorted.
std::vector<std::string> FindScenes(const std::string& root);

// Folders at `root` or below that hold some of a layout's files but not
// all, each as "DIR has 2 of the 2001 layout's files but not disp2.pgm".
std::vector<std::string> FindIncompleteScenes(const std::string& root);

}  // namespace stereocell::eval
