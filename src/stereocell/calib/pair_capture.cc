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
    // OpenCV's back ends warn on stderr for a device they cannot open;
    // the error below says it once.
    const auto level = cv::utils::logging::getLogLevel();
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    const bool opened = c->open(d) && c->isOpened();
    cv::utils::logging::setLogLevel(level);
    if (!opened) {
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
    camera_ = true;
  } else if (spec.side_by_side_device >= 0) {
    open_device(&a_, spec.side_by_side_device);
    split_ = true;
    camera_ = true;
  } else if (!spec.side_by_side_video.empty()) {
    open_file(&a_, spec.side_by_side_video);
    split_ = true;
  } else {
    open_file(&a_, spec.left_video);
    open_file(&b_, spec.right_video);
    // Two videos of one rig pair up frame by frame: the same size, and the
    // same length where the files say.
    const auto prop = [](cv::VideoCapture& c, int p) {
      return static_cast<long>(c.get(p));
    };
    const long wa = prop(a_, cv::CAP_PROP_FRAME_WIDTH),
               ha = prop(a_, cv::CAP_PROP_FRAME_HEIGHT),
               wb = prop(b_, cv::CAP_PROP_FRAME_WIDTH),
               hb = prop(b_, cv::CAP_PROP_FRAME_HEIGHT);
    if (wa != wb || ha != hb) {
      throw InvalidInput("'" + spec.left_video + "' is " + std::to_string(wa) +
                         "x" + std::to_string(ha) + " but '" +
                         spec.right_video + "' is " + std::to_string(wb) + "x" +
                         std::to_string(hb) +
                         ": a rig's two videos have one frame size");
    }
    const long na = prop(a_, cv::CAP_PROP_FRAME_COUNT),
               nb = prop(b_, cv::CAP_PROP_FRAME_COUNT);
    if (na > 0 && nb > 0 && na != nb) {
      throw InvalidInput("'" + spec.left_video + "' has " + std::to_string(na) +
                         " frames but '" + spec.right_video + "' has " +
                         std::to_string(nb) +
                         ": a rig's two videos pair up frame by frame");
    }
  }
}

std::string PairSource::Describe() const {
  if (spec_.left_device >= 0) {
    return "camera " + std::to_string(spec_.left_device) + " and camera " +
           std::to_string(spec_.right_device);
  }
  if (spec_.side_by_side_device >= 0) {
    return "side-by-side camera " + std::to_string(spec_.side_by_side_device);
  }
  if (!spec_.side_by_side_video.empty()) {
    return "'" + spec_.side_by_side_video + "'";
  }
  return "'" + spec_.left_video + "' and '" + spec_.right_video + "'";
}

bool PairSource::Stop(const std::string& why, bool error) {
  ended_ = why;
  error_ = error;
  return false;
}

bool PairSource::Next(cv::Mat* left, cv::Mat* right) {
  if (!ended_.empty()) return false;
  const std::string at = " after " + std::to_string(frames_) + " frames";
  if (split_) {
    cv::Mat frame;
    if (!a_.read(frame) || frame.empty()) {
      return camera_ ? Stop(Describe() + " stopped delivering" + at, true)
                     : Stop("the end of " + Describe(), false);
    }
    const int half = frame.cols / 2;
    *left = frame(cv::Rect(0, 0, half, frame.rows)).clone();
    *right = frame(cv::Rect(half, 0, half, frame.rows)).clone();
    ++frames_;
    return true;
  }
  // Both grabbed before either is decoded: the closest pair in time.
  const bool got_a = a_.grab();
  const bool got_b = got_a && b_.grab();
  const std::string name_a = camera_
                                 ? "camera " + std::to_string(spec_.left_device)
                                 : "'" + spec_.left_video + "'";
  const std::string name_b =
      camera_ ? "camera " + std::to_string(spec_.right_device)
              : "'" + spec_.right_video + "'";
  if (!got_a || !got_b) {
    if (camera_) {
      return Stop((got_a ? name_b : name_a) + " stopped delivering" + at, true);
    }
    // At the end of the left video the right one must end too.
    if (!got_a && !b_.grab()) return Stop("the end of " + Describe(), false);
    return Stop((got_a ? name_b : name_a) + " ended" + at + ", before " +
                    (got_a ? name_a : name_b),
                true);
  }
  if (!a_.retrieve(*left) || left->empty()) {
    return Stop(
        name_a + ": frame " + std::to_string(frames_) + " cannot be decoded",
        true);
  }
  if (!b_.retrieve(*right) || right->empty()) {
    return Stop(
        name_b + ": frame " + std::to_string(frames_) + " cannot be decoded",
        true);
  }
  ++frames_;
  return true;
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
