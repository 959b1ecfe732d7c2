// `stereocell bench` reproduces the independently measured figure for
// OpenCV's default SGBM on MiddEval3 (21.80 % dense bad-2, data README),
// which checks the readers, the mask and the metric together.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <filesystem>
#include <fstream>

namespace stereocell {
namespace {

TEST(CliBench, ReproducesTheReferenceFigureForOpenCvDefault) {
  STEREOCELL_REQUIRE_DATA(data, "middlebury/eval3-trainingQ");
  testing::TempDir out;
  const auto r = testing::RunCli({"bench",
                                  "--data",
                                  data,
                                  "--matchers",
                                  "sgm,opencv-sgbm3way,opencv-sgbm3way-tuned",
                                  "--repeat",
                                  "1",
                                  "--json",
                                  out / "b.json",
                                  "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(out / "b.json");
  const auto json = nlohmann::json::parse(in);
  const auto& def = json["matchers"]["opencv-sgbm3way"];
  EXPECT_NEAR(def["mean_bad2_pct"].get<double>(), 21.80, 0.3);
  EXPECT_EQ(def["scenes"].size(), 9u);
  // Exactly the documented keys.
  EXPECT_EQ(json.size(), 1u);
  for (const auto& [name, m] : json["matchers"].items()) {
    EXPECT_EQ(m.size(), 3u) << name;
    EXPECT_TRUE(m.contains("mean_bad2_pct") && m.contains("median_ms"));
    for (const auto& [scene, s] : m["scenes"].items()) {
      EXPECT_EQ(s.size(), 5u) << name << " " << scene;
      for (const char* key :
           {"bad2_pct", "bad1_pct", "avgerr_px", "coverage_pct", "ms"}) {
        EXPECT_TRUE(s.contains(key)) << scene << " " << key;
      }
    }
  }
  // Our matcher: at most 0.55 x the default's dense bad-2 (its time is a
  // benchmark figure, see docs/BENCHMARKS.md).
  EXPECT_LE(json["matchers"]["sgm"]["mean_bad2_pct"].get<double>(),
            0.55 * def["mean_bad2_pct"].get<double>());
  // The tuned preset is clearly better (stated: 11.37 %).
  EXPECT_LT(
      json["matchers"]["opencv-sgbm3way-tuned"]["mean_bad2_pct"].get<double>(),
      13.0);
}

// The 2001 scenes as Middlebury released them (views 2 and 6, disparity
// x 8; Tsukuba's scene1.row3.col3/col4 and truedisp.row3.col3.pgm) are
// scored; a folder missing its ground truth is named with what it misses.
TEST(CliBench, ScoresThe2001ScenesInTheirOriginalLayout) {
  STEREOCELL_REQUIRE_DATA(data, "middlebury/2001");
  testing::TempDir out;
  namespace fs = std::filesystem;
  fs::create_directories(out / "orig/venus");
  for (const char* f : {"im2.ppm", "im6.ppm", "disp2.pgm", "disp6.pgm"}) {
    fs::copy_file(data + "/Venus/" + f, out / (std::string("orig/venus/") + f));
  }
  fs::create_directories(out / "orig/tsukuba");
  for (const auto& [from, to] :
       {std::pair{"imL.png", "scene1.row3.col3.ppm"},
        std::pair{"imR.png", "scene1.row3.col4.ppm"}}) {
    ASSERT_TRUE(cv::imwrite(out / (std::string("orig/tsukuba/") + to),
                            cv::imread(data + "/Tsukuba/" + from)));
  }
  fs::copy_file(data + "/Tsukuba/truedisp.pgm",
                out / "orig/tsukuba/truedisp.row3.col3.pgm");
  auto bench = [&](const std::string& dir, const std::string& json) {
    return testing::RunCli({"bench",
                            "--data",
                            dir,
                            "--matchers",
                            "opencv-sgbm3way",
                            "--repeat",
                            "1",
                            "--json",
                            json,
                            "-q"});
  };
  const auto r = bench(out / "orig", out / "orig.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(out / "orig.json");
  const auto scenes =
      nlohmann::json::parse(in)["matchers"]["opencv-sgbm3way"]["scenes"];
  ASSERT_EQ(scenes.size(), 2u) << scenes;
  // Without the evaluation page's masks every known pixel is scored,
  // occluded ones too: SGBM's figures there are 5-10 %, a wrong scale or
  // pairing would give over 50 %.
  EXPECT_GT(scenes["tsukuba"]["coverage_pct"].get<double>(), 50);
  EXPECT_LT(scenes["tsukuba"]["bad2_pct"].get<double>(), 25);
  EXPECT_LT(scenes["venus"]["bad2_pct"].get<double>(), 25);
  fs::remove(out / "orig/venus/disp2.pgm");
  fs::remove_all(out / "orig/tsukuba");
  const auto missing = bench(out / "orig", out / "none.json");
  EXPECT_EQ(missing.exit_code, 3) << missing.err;
  ASSERT_EQ(missing.err_lines().size(), 1u) << missing.err;
  EXPECT_NE(missing.err.find("but not disp2.pgm"), std::string::npos)
      << missing.err;
  EXPECT_FALSE(fs::exists(out / "none.json"));
}

TEST(CliBench, BadInput) {
  testing::TempDir out;
  const auto missing = testing::RunCli({"bench", "--data", out / "none", "-q"});
  EXPECT_EQ(missing.exit_code, 3) << missing.err;
  EXPECT_EQ(missing.err_lines().size(), 1u) << missing.err;
  const auto unknown = testing::RunCli(
      {"bench", "--data", out.path(), "--matchers", "nope", "-q"});
  EXPECT_EQ(unknown.exit_code, 2) << unknown.err;
  EXPECT_NE(unknown.err.find("unknown matcher 'nope'"), std::string::npos);
}

}  // namespace
}  // namespace stereocell
