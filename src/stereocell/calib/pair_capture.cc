#include "stereocell/calib/pair_capture.h"

#include "stereocell/core/error.h"
#include "stereocell/core/options.h"

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <filesystem>

namespace stereocell::calib {

bool PairSourceSpec::Check(std::string* error) const {
  const int given = (left_device >= 0 || right_device >= 0 ? 1 : 0) +
                    (side_by_side_device >= 0 ? 1 : 0) +
                    (!side_by_side_video.empty() ? 1 : 0) +
                    (!left_video.empty() || !right_video.empty() ? 1 : 0);
  if (given != 1) {
    return ViolatedConstraint(error,
                              "PairSourceSpec",
                              "sources",
                              given,
                              "exactly one of: --left-device and "
                              "--right-device, --side-by-side, "
                              "--side-by-side-video, --left-video and "
                              "--right-video");
  }
  if ((left_device >= 0) != (right_device >= 0)) {
    return ViolatedConstraint(error,
                              "PairSourceSpec",
                              "right_device",
                              right_device,
                              "both devices, left and right");
  }
  if (left_video.empty() != right_video.empty()) {
    return ViolatedConstraint(error,
                              "PairSourceSpec",
                              "right_video",
                              right_video,
                              "both videos, left and right");
  }
  return true;
}

PairSource::PairSource(const PairSourceSpec& spec) : spec_(spec) {
  CheckOptionsOrThrow(spec);
  // FFmpeg logs its own decoding errors on stderr ("Invalid PNG signature"
  // for a file that is no video); the errors here say it once. Read by
  // OpenCV when its FFmpeg back end starts; a user's setting wins.
  setenv("OPENCV_FFMPEG_LOGLEVEL", "-8", 0);
  auto open_device = [](cv::VideoCapture* c, int d) {
    if (!c->open(d)) {
      throw IoError("camera device " + std::to_string(d) +
                    " cannot be opened (is it /dev/video" + std::to_string(d) +
                    "?)");
    }
  };
  auto open_file = [](cv::VideoCapture* c, const std::string& f) {
    if (!std::filesystem::is_regular_file(f)) {
      throw IoError("'" + f + "': no such file");
    }
    // OpenCV's video back ends print their own warnings for a file they
    // cannot read; the error below says it once.
    const auto level = cv::utils::logging::getLogLevel();
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    const bool opened = c->open(f) && c->isOpened();
    cv::utils::logging::setLogLevel(level);
    if (!opened) throw IoError("'" + f + "': cannot be read as a video");
  };
  if (spec.left_device >= 0) {
    open_device(&a_, spec.left_device);
    open_device(&b_, spec.right_device);
  } else if (spec.side_by_side_device >= 0) {
    open_device(&a_, spec.side_by_side_device);
    split_ = true;
  } else if (!spec.side_by_side_video.empty()) {
    open_file(&a_, spec.side_by_side_video);
    split_ = true;
  } else {
    open_file(&a_, spec.left_video);
    open_file(&b_, spec.right_video);
  }
}

bool PairSource::Next(cv::Mat* left, cv::Mat* right) {
  if (split_) {
    cv::Mat frame;
    if (!a_.read(frame) || frame.empty()) return false;
    const int half = frame.cols / 2;
    *left = frame(cv::Rect(0, 0, half, frame.rows)).clone();
    *right = frame(cv::Rect(half, 0, half, frame.rows)).clone();
    return true;
  }
  // Both grabbed before either is decoded: the closest pair in time.
  if (!a_.grab() || !b_.grab()) return false;
  return a_.retrieve(*left) && b_.retrieve(*right) && !left->empty() &&
         !right->empty();
}

bool CaptureOptions::Check(std::string* error) const {
  if (pairs < 1) {
    return ViolatedConstraint(
        error, "CaptureOptions", "pairs", pairs, "pairs >= 1");
  }
  if (every < 1) {
    return ViolatedConstraint(
        error, "CaptureOptions", "every", every, "every >= 1");
  }
  if (max_frames < 1) {
    return ViolatedConstraint(
        error, "CaptureOptions", "max_frames", max_frames, "max_frames >= 1");
  }
  return !board || board->Check(error);
}

CaptureSummary CapturePairs(
    PairSource* source,
    const CaptureOptions& o,
    const std::function<void(const CapturedPair&)>& keep) {
  CheckOptionsOrThrow(o);
  CaptureSummary s;
  std::vector<std::vector<cv::Point2f>> views;
  cv::Mat left, right;
  while (s.kept < o.pairs && s.frames < o.max_frames &&
         source->Next(&left, &right)) {
    const int frame = s.frames++;
    if (frame % o.every != 0) continue;
    ++s.looked_at;
    CapturedPair pair{left, right, frame, {}};
    if (o.board) {
      cv::Mat gl, gr;
      cv::cvtColor(left, gl, cv::COLOR_BGR2GRAY);
      cv::cvtColor(right, gr, cv::COLOR_BGR2GRAY);
      // The chessboard's fast detector; a ChArUco board counts when enough
      // of its corners show in both images.
      const Detector detector = DetectorsFor(*o.board).front();
      const auto cl = DetectBoardPoints(gl, *o.board, detector);
      const auto cr =
          cl ? DetectBoardPoints(gr, *o.board, detector) : std::nullopt;
      // Whole boards in both, or identified corners enough in common.
      bool usable = cl && cr;
      if (usable && (!cl->ids.empty() || !cr->ids.empty())) {
        std::vector<int> shared;
        for (int id : cl->ids.empty() ? std::vector<int>{} : cl->ids) {
          if (cr->ids.empty() ||
              std::binary_search(cr->ids.begin(), cr->ids.end(), id)) {
            shared.push_back(id);
          }
        }
        if (cl->ids.empty()) shared = cr->ids;
        usable = UsablePointIds(shared, o.board->cols);
      }
      if (!usable) {
        ++s.rejected;
        continue;
      }
      views.push_back(cl->points);
      pair.coverage =
          ComputeCoverage(views, o.board->cols, o.board->rows, left.size());
    }
    ++s.kept;
    keep(pair);
  }
  return s;
}

}  // namespace stereocell::calib
