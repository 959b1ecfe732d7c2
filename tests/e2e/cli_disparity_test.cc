// `stereocell disparity` end to end: the maps it writes against a known
// shift, config files, and bad input.
#include "stereocell/io/pfm.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <cmath>
#include <filesystem>
#include <fstream>

namespace stereocell {
namespace {

// A textured pair shifted by 9 px (right(x) = left(x + 9)).
void WritePair(const testing::TempDir& dir, int w = 241, int h = 121) {
  cv::Mat texture(h, w + 32, CV_8UC3);
  cv::RNG rng(5);
  rng.fill(texture, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(texture, texture, cv::Size(3, 3), 0.7);
  cv::imwrite(dir / "l.png", texture(cv::Rect(0, 0, w, h)));
  cv::imwrite(dir / "r.png", texture(cv::Rect(9, 0, w, h)));
}

// Share of pixels right of the searched range with |d - 9| <= 1.
double ShareAtNine(const cv::Mat& d) {
  int good = 0, total = 0;
  for (int y = 5; y < d.rows - 5; ++y)
    for (int x = 40; x < d.cols - 5; ++x) {
      ++total;
      good += std::abs(d.at<float>(y, x) - 9.0f) <= 1.0f;
    }
  return static_cast<double>(good) / total;
}

TEST(CliDisparity, WritesTheShiftAsPfmAndPicture) {
  testing::TempDir dir;
  WritePair(dir);
  for (const char* matcher : {"sgm", "opencv-sgbm3way", "opencv-bm"}) {
    const auto r = testing::RunCli({"disparity",
                                    dir / "l.png",
                                    dir / "r.png",
                                    "--matcher",
                                    matcher,
                                    "--num-disparities",
                                    "32",
                                    "-o",
                                    dir / "d.pfm",
                                    "--json",
                                    dir / "s.json",
                                    "--confidence",
                                    dir / "c.png",
                                    "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const cv::Mat d = io::ReadPfm(dir / "d.pfm");
    const cv::Mat c = cv::imread(dir / "c.png", cv::IMREAD_UNCHANGED);
    ASSERT_EQ(c.type(), CV_8UC1) << matcher;
    // Where it is sure (confidence above a quarter), it is right.
    EXPECT_GT(ShareAtNine(d.clone().setTo(NAN, c < 64)), 0.5) << matcher;
    ASSERT_EQ(d.size(), cv::Size(241, 121));
    EXPECT_GT(ShareAtNine(d), std::string(matcher) == "opencv-bm" ? 0.6 : 0.95)
        << matcher;
    const cv::Mat picture = cv::imread(dir / "d.png");
    EXPECT_EQ(picture.size(), d.size());
    std::ifstream in(dir / "s.json");
    const auto json = nlohmann::json::parse(in);
    EXPECT_EQ(json["matcher"]["matcher"], matcher);
    EXPECT_EQ(json["matcher"]["num_disparities"], 32);
  }
}

TEST(CliDisparity, ConfigFileAndFlagsThatOverrideIt) {
  testing::TempDir dir;
  WritePair(dir);
  {
    std::ofstream out(dir / "m.json");
    out << R"({"matcher": "sgm", "num_disparities": 24,
              "settings": {"fill_holes": false, "median_size": 0}})";
  }
  const auto r = testing::RunCli({"disparity",
                                  dir / "l.png",
                                  dir / "r.png",
                                  "--matcher-config",
                                  dir / "m.json",
                                  "--num-disparities",
                                  "32",
                                  "-o",
                                  dir / "d.pfm",
                                  "--json",
                                  dir / "s.json",
                                  "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(dir / "s.json");
  const auto json = nlohmann::json::parse(in);
  EXPECT_EQ(json["matcher"]["num_disparities"], 32);  // the flag wins
  EXPECT_EQ(json["effective_settings"]["fill_holes"], false);
  EXPECT_EQ(json["effective_settings"]["median_size"], 0);
  EXPECT_EQ(json["effective_settings"]["p1"], 10);  // default kept
}

TEST(CliDisparity, BadInputGivesOneLineAndNoOutput) {
  testing::TempDir dir;
  WritePair(dir);
  cv::imwrite(dir / "small.png", cv::Mat(50, 60, CV_8UC3, cv::Scalar(9)));
  {
    std::ofstream out(dir / "bad.json");
    out << R"({"matcher": "sgm", "settings": {"p3": 1}})";
  }
  const std::vector<testing::RejectedRun> cases = {
      {{dir / "none.png", dir / "r.png"}, 3, "none.png"},
      {{dir / "l.png", dir / "small.png"}, 3, "small.png"},
      {{dir / "l.png", dir / "r.png", "--num-disparities", "256"},
       2,
       "disparity range"},
      {{dir / "l.png", dir / "r.png", "--matcher-config", dir / "bad.json"},
       2,
       "'p3'"},
      {{dir / "l.png", dir / "r.png", "--matcher", "sgm", "--wls"}, 2, "wls"},
  };
  testing::ExpectRejected("disparity",
                          cases,
                          {"-o", dir / "out.pfm", "-q"},
                          {dir / "out.pfm", dir / "out.png"});
}

}  // namespace
}  // namespace stereocell
