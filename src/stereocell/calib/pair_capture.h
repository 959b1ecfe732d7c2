// Capturing stereo pairs for calibration: from two cameras, one
// side-by-side stereo device, or two video files. Frames are grabbed from
// both sources before either is decoded, so that the two images of a pair
// are as close in time as the devices allow. With a board, only pairs in
// which both images show the whole board are kept, and each kept pair
// reports how well the views so far cover the image (Coverage).
#pragma once

#include "stereocell/calib/board.h"
#include "stereocell/calib/coverage.h"

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace stereocell::calib {

struct PairSourceSpec {
  // Exactly one of: two devices, one side-by-side device, two videos.
  int left_device = -1, right_device = -1;
  int side_by_side_device = -1;
  std::string side_by_side_video;  // a side-by-side video file
  std::string left_video, right_video;
  bool Check(std::string* error) const;
};

class PairSource {
 public:
  // Opens the sources; throws IoError naming the device or file, and
  // InvalidInput naming both videos when they differ in frame size or
  // (where the files say) in length.
  explicit PairSource(const PairSourceSpec& spec);
  // The next pair (BGR); false at the end of a video or when a device
  // stops delivering (ended() then says which, error() whether that is
  // an error: a camera that stopped, one video ending before the other).
  bool Next(cv::Mat* left, cv::Mat* right);
  // Cameras deliver frames whether or not they are read; videos wait.
  bool is_camera() const { return camera_; }
  const std::string& ended() const { return ended_; }
  bool error() const { return error_; }
  int frames_read() const { return frames_; }
  // "camera 0 and camera 1", "'a.avi' and 'b.avi'", ...
  std::string Describe() const;

 private:
  bool Stop(const std::string& why, bool error);
  PairSourceSpec spec_;
  cv::VideoCapture a_, b_;
  bool split_ = false, camera_ = false, error_ = false;
  int frames_ = 0;
  std::string ended_;
};

struct CaptureOptions {
  std::optional<BoardSpec> board;  // keep only pairs showing it whole
  int pairs = 20;                  // stop after this many kept pairs
  int every = 1;                   // look at every Nth frame
  int max_frames = 100000;         // stop after this many frames
  bool Check(std::string* error) const;
};

struct CapturedPair {
  cv::Mat left, right;
  int frame = 0;      // index of the frame it came from
  Coverage coverage;  // of the kept left views so far (with a board)
};

struct CaptureSummary {
  int frames = 0, looked_at = 0, kept = 0, rejected = 0;
};

// Reads pairs from `source` until options.pairs are kept or it ends;
// `keep` gets each kept pair (to write it, show it, report it).
CaptureSummary CapturePairs(
    PairSource* source,
    const CaptureOptions& options,
    const std::function<void(const CapturedPair&)>& keep);

}  // namespace stereocell::calib
