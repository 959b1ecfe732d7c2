#include "tests/testing/top_down_rig.h"

#include "stereocell/io/rig_yaml.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/testing/cli_runner.h"
#include <vector>

namespace stereocell::testing {

bool TopDownBoardPose(const std::string& data,
                      const std::string& out_dir,
                      const std::string& nn,
                      BoardPose* pose,
                      std::string* error) {
  const std::string rig_path = out_dir + "/rig.yaml";
  const CliResult calib = RunCli({"calibrate",
                                  "--left",
                                  data + "/left*.png",
                                  "--right",
                                  data + "/right*.png",
                                  "--board",
                                  "8x5",
                                  "--square-mm",
                                  "15",
                                  "-o",
                                  rig_path,
                                  "--quiet"});
  if (calib.exit_code != 0) {
    *error = "calibrate: " + calib.err;
    return false;
  }
  const CliResult rect = RunCli({"rectify",
                                 data + "/left" + nn + ".png",
                                 data + "/right" + nn + ".png",
                                 "--rig",
                                 rig_path,
                                 "-o",
                                 out_dir + "/rect",
                                 "--quiet"});
  if (rect.exit_code != 0) {
    *error = "rectify: " + rect.err;
    return false;
  }
  const StereoRig rig = io::ReadRigYaml(rig_path);
  const cv::Mat image =
      cv::imread(out_dir + "/rect/left_rect.png", cv::IMREAD_GRAYSCALE);
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCorners(image, cv::Size(8, 5), corners)) {
    *error = "no board in the rectified left image of pair " + nn;
    return false;
  }
  cv::cornerSubPix(image,
                   corners,
                   cv::Size(11, 11),
                   cv::Size(-1, -1),
                   cv::TermCriteria(3, 30, 0.01));
  std::vector<cv::Point3f> board;
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 8; ++x) board.emplace_back(15.0f * x, 15.0f * y, 0.0f);
  }
  const cv::Matx33d k = rig.rectification.projection_left.get_minor<3, 3>(0, 0);
  cv::Vec3d rvec;
  if (!cv::solvePnP(
          board, corners, k, cv::noArray(), rvec, pose->translation_mm)) {
    *error = "solvePnP failed on pair " + nn;
    return false;
  }
  cv::Rodrigues(rvec, pose->rotation);
  return true;
}

}  // namespace stereocell::testing
