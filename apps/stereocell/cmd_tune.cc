#include "apps/stereocell/cmd_tune.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"
#include "stereocell/io/rig_file.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/stereo/disparity.h"
#include "stereocell/stereo/matcher.h"

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include "apps/stereocell/cli_common.h"
#include "apps/stereocell/stereo_input.h"
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>

namespace stereocell::cli {
namespace {

constexpr const char* kWindow = "stereocell tune";

struct TuneArgs {
  std::string left, right, rig;
  bool rectified = false;
  std::string out = "matcher.json";
  CommonFlags common;
};

// A trackbar: its name, largest position and start.
struct Bar {
  const char* name;
  int max;
  int start;
};
const std::array<Bar, 10> kBars = {{{"matcher 0 sgm 1 sgbm 2 bm", 2, 0},
                                    {"min disparity", 256, 0},
                                    {"disparities / 16", 16, 8},
                                    {"block / census (2n+1)", 10, 2},
                                    {"P1", 100, 10},
                                    {"P2", 400, 60},
                                    {"uniqueness %", 50, 5},
                                    {"speckle window", 200, 0},
                                    {"speckle range", 32, 2},
                                    {"LR check", 1, 1}}};

// The matcher spec the trackbar positions stand for.
stereo::MatcherSpec SpecOf(const std::array<int, 10>& v) {
  stereo::MatcherSpec s;
  const char* names[] = {"sgm", "opencv-sgbm3way", "opencv-bm"};
  s.name = names[v[0]];
  s.range.min_disparity = v[1];
  s.range.num_disparities = 16 * std::max(1, v[2]);
  const int block = 2 * v[3] + 1;
  nlohmann::json& j = s.settings;
  if (s.name == "sgm") {
    j["census_width"] = std::min(9, block);
    j["census_height"] = std::min(7, block);
    j["p1"] = std::max(1, v[4]);
    j["p2"] = std::max(std::max(1, v[4]), v[5]);
    j["uniqueness"] = 1.0 - v[6] / 100.0;
    j["speckle_window"] = v[7];
    j["speckle_range"] = std::max(1, v[8]);
    j["lr_max_diff"] = v[9] ? 1 : -1;
  } else {
    j["block_size"] = s.name == "opencv-bm" ? std::max(5, block) : block;
    if (s.name != "opencv-bm") {
      j["p1"] = v[4];
      j["p2"] = std::max(v[4] + 1, v[5]);
    }
    j["uniqueness_ratio"] = v[6];
    j["speckle_window"] = v[7];
    j["speckle_range"] = v[8];
    j["disp12_max_diff"] = v[9] ? 1 : -1;
  }
  return s;
}

void Text(cv::Mat* m, const std::string& text, int line) {
  const cv::Point at(10, 24 + 22 * line);
  cv::putText(
      *m, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 4, cv::LINE_AA);
  cv::putText(*m,
              text,
              at,
              cv::FONT_HERSHEY_SIMPLEX,
              0.6,
              {255, 255, 255},
              1,
              cv::LINE_AA);
}

void RunTune(const TuneArgs& args) {
  ApplyCommonFlags(args.common);
  const StereoPair pair =
      ReadStereoPair(args.left, args.right, args.rig, args.rectified);
  cv::namedWindow(kWindow, cv::WINDOW_AUTOSIZE);
  for (const Bar& b : kBars) {
    cv::createTrackbar(b.name, kWindow, nullptr, b.max);
    cv::setTrackbarPos(b.name, kWindow, b.start);
  }
  std::array<int, 10> shown{};
  shown.fill(-1);
  cv::Mat view;
  stereo::MatcherSpec spec;
  // Z = f B / (d + doffs); doffs is 0 but for Middlebury's calib.txt.
  double doffs = 0;
  if (!args.rig.empty()) {
    StereoRig rig = io::ReadAnyRig(args.rig);
    if (!rig.has_rectification) rig = rectify::WithRectification({}, rig);
    doffs = rig.rectification.doffs_px();
  }
  for (;;) {
    std::array<int, 10> now{};
    for (std::size_t i = 0; i < kBars.size(); ++i) {
      now[i] = cv::getTrackbarPos(kBars[i].name, kWindow);
    }
    if (now != shown) {
      shown = now;
      spec = SpecOf(now);
      try {
        cv::Mat disparity =
            stereo::MakeMatcher(spec)->Compute(pair.left, pair.right);
        view = stereo::ColourizeDisparity(
            disparity, spec.range.min_disparity + spec.range.num_disparities);
        const double valid = cv::countNonZero(disparity == disparity);
        char line[200];
        std::snprintf(line,
                      sizeof line,
                      "%s, disparities %d to %d, %.0f %% measured",
                      spec.name.c_str(),
                      spec.range.min_disparity,
                      spec.range.min_disparity + spec.range.num_disparities,
                      100 * valid / static_cast<double>(disparity.total()));
        Text(&view, line, 0);
        if (pair.baseline_mm > 0) {
          const double fb = pair.f_px * pair.baseline_mm;
          const double near = fb / (spec.range.min_disparity +
                                    spec.range.num_disparities + doffs);
          const double lo = spec.range.min_disparity + doffs;
          std::snprintf(
              line,
              sizeof line,
              "depth covered: %.0f mm to %s",
              near,
              lo > 0 ? (std::to_string(static_cast<int>(std::lround(fb / lo))) +
                        " mm")
                           .c_str()
                     : "infinity");
        } else {
          std::snprintf(
              line, sizeof line, "depth covered: give --rig to see it in mm");
        }
        Text(&view, line, 1);
        Text(&view, "s: save settings   q: quit", 2);
      } catch (const Error& e) {
        view = cv::Mat(pair.left.size(), CV_8UC3, cv::Scalar(40, 40, 40));
        Text(&view, e.what(), 0);
      }
      cv::imshow(kWindow, view);
    }
    const int key = cv::waitKey(30);
    if (key == 'q' || key == 27) break;
    if (key == 's') {
      io::OutputSet outputs({args.left, args.right});
      const std::string shot = WithExtension(args.out, ".png");
      outputs.Add(args.out);
      outputs.Add(shot);
      WriteJson(&outputs, args.out, stereo::MatcherSpecToJson(spec));
      outputs.Write(shot,
                    [&](const std::string& t) { io::WriteImage(t, view); });
      CommitAndReport(&outputs);
    }
    if (cv::getWindowProperty(kWindow, cv::WND_PROP_VISIBLE) < 1) break;
  }
  cv::destroyAllWindows();
}

}  // namespace

void SetupTune(CLI::App* app) {
  auto args = std::make_shared<TuneArgs>();
  CLI::App* cmd = app->add_subcommand(
      "tune",
      "Trackbars over the matcher's settings with the live disparity; 's' "
      "saves them as a --matcher-config file (and a picture), 'q' quits");
  cmd->add_option("left", args->left, "Left image")->required();
  cmd->add_option("right", args->right, "Right image")->required();
  cmd->add_option("--rig",
                  args->rig,
                  "Rig (rectifies the pair and shows the depth range in mm)");
  AddRectifiedFlag(cmd, &args->rectified);
  cmd->add_option("-o,--out", args->out, "The settings file (JSON)")
      ->capture_default_str();
  AddCommonFlags(cmd, &args->common);
  cmd->callback([args] { RunTune(*args); });
}

}  // namespace stereocell::cli
