// `stereocell demo` end to end: it needs no data, exits 0, and its summary
// compares every stage with the synthetic truth.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <filesystem>
#include <fstream>

namespace stereocell {
namespace {
namespace fs = std::filesystem;

TEST(CliDemo, RunsTheMainJobAndMeetsItsFigures) {
  testing::TempDir out;
  const auto r = testing::RunCli({"demo", "-o", out / "demo", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(out / "demo/summary.json");
  const auto summary = nlohmann::json::parse(in);
  const auto& c = summary["calibration"];
  EXPECT_LT(c["rms_px"].get<double>(), 0.3);
  EXPECT_LT(std::abs(c["baseline_error_pct"].get<double>()), 0.3);
  EXPECT_LT(std::abs(c["focal_error_pct"].get<double>()), 0.3);
  // Every rendered board was found and used.
  EXPECT_EQ(c["pairs_used"].get<int>(), 10);
  const auto& d = summary["disparity"];
  // OpenCV's SGBM on the textured synthetic stage, scored on pixels both
  // cameras see.
  EXPECT_LT(d["bad2_pct"].get<double>(), 5.0);
  EXPECT_GT(d["coverage_pct"].get<double>(), 80.0);
  EXPECT_LT(summary["depth"]["median_abs_error_mm"].get<double>(), 5.0);
  // The stage's objects against its truth (seed 1: 5 of 5, every class
  // right, heights within 0.71 mm on average and 1.07 mm at most).
  const auto& o = summary["objects"];
  EXPECT_GE(o["recall"].get<double>(), 0.99);
  EXPECT_GE(o["precision"].get<double>(), 0.99);
  EXPECT_GE(o["class_accuracy"].get<double>(), 0.99);
  EXPECT_LT(o["mean_height_error_mm"].get<double>(), 2.0);
  EXPECT_LT(o["max_height_error_mm"].get<double>(), 5.0);
  EXPECT_LT(o["mean_centre_error_mm"].get<double>(), 3.0);
  for (const auto& [name, path] : summary["artifacts"].items()) {
    EXPECT_TRUE(fs::exists(path.get<std::string>())) << name;
  }
}

TEST(CliDemo, OutputIntoAFileIsBadInputAndWritesNothing) {
  testing::TempDir out;
  { std::ofstream(out / "file") << "x"; }
  const auto r = testing::RunCli({"demo", "-o", out / "file", "-q"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(r.err_lines().size(), 1u) << r.err;
  EXPECT_EQ(std::distance(fs::directory_iterator(out.path()),
                          fs::directory_iterator()),
            1);
}

}  // namespace
}  // namespace stereocell
