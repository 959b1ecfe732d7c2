// Middlebury calib.txt: an already-rectified rig (MiddEval3 and the 2014
// datasets).
//
//   cam0=[f 0 cx0; 0 f cy; 0 0 1]
//   cam1=[f 0 cx1; 0 f cy; 0 0 1]
//   doffs=cx1-cx0   baseline=B (mm)   width=W   height=H   ndisp=N
//   vmin=.. vmax=.. (optional)
//
// Whitespace around keys, values and inside brackets is irregular in the
// wild (" doffs= 32.778 ", "cam0=[ 999.421 0 294.182 ; ...]"), so the parser
// trims everything. Depth: Z[mm] = baseline * f / (d + doffs).
#pragma once

#include "stereocell/core/stereo_rig.h"

#include <opencv2/core.hpp>

#include <string>

namespace stereocell::io {

struct MiddleburyCalib {
  cv::Matx33d cam0;
  cv::Matx33d cam1;
  double doffs_px = 0;
  double baseline_mm = 0;
  int width = 0;
  int height = 0;
  int ndisp = 0;  // 0 when absent
  double vmin = 0, vmax = 0;
};

// Parses a calib.txt; throws InvalidInput naming the file and the key.
MiddleburyCalib ReadMiddleburyCalib(const std::string& path);
// Parses calib.txt text; `name` is used in error messages.
MiddleburyCalib ParseMiddleburyCalib(const std::string& text,
                                     const std::string& name);

// The rig of an already-rectified Middlebury pair: no distortion, identity
// rotation, t = (-baseline, 0, 0), and a rectification whose Q gives
// Z = f * B / (d + doffs).
StereoRig MiddleburyRig(const MiddleburyCalib& calib);

}  // namespace stereocell::io
