// `stereocell clean` end to end on a cloud with a known table and box.
#include "stereocell/io/point_cloud_file.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <cmath>
#include <filesystem>
#include <fstream>

namespace stereocell {
namespace {

// A level table 700 mm from the camera (z = 700) with a 30 mm box top.
void WriteStage(const std::string& path) {
  cv::RNG rng(4);
  PointSet c;
  for (int i = 0; i < 20000; ++i) {
    c.points.emplace_back(static_cast<float>(rng.uniform(-300.0, 300.0)),
                          static_cast<float>(rng.uniform(-200.0, 200.0)),
                          static_cast<float>(700.0 + rng.gaussian(0.3)));
  }
  for (int i = 0; i < 2000; ++i) {
    c.points.emplace_back(static_cast<float>(rng.uniform(0.0, 40.0)),
                          static_cast<float>(rng.uniform(0.0, 40.0)),
                          static_cast<float>(670.0 + rng.gaussian(0.3)));
  }
  c.colours.assign(c.size(), cv::Vec3b(200, 100, 50));
  io::WritePointSet(path, c, io::CloudFormat::kPlyBinary);
}

TEST(CliClean, TableFrameAndTableRemoval) {
  testing::TempDir dir;
  WriteStage(dir / "in.ply");
  const auto r = testing::RunCli({"clean",
                                  dir / "in.ply",
                                  "-o",
                                  dir / "out.xyz",
                                  "--remove-table",
                                  "--outlier-neighbours",
                                  "10",
                                  "--json",
                                  dir / "s.json",
                                  "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const PointSet out = io::ReadPointSet(dir / "out.xyz");
  ASSERT_GT(out.size(), 1900u);
  ASSERT_LT(out.size(), 2100u);
  for (const auto& p : out.points) ASSERT_NEAR(p.z, 30.0f, 2.0f);
  std::ifstream in(dir / "s.json");
  const auto json = nlohmann::json::parse(in);
  EXPECT_NEAR(json["table_plane"]["offset_mm"].get<double>(), 700.0, 0.2);
  EXPECT_EQ(json["frame"], "table");
  EXPECT_EQ(json["steps"].size(), 4u);  // outliers, plane, removal, frame
}

TEST(CliClean, BadInputGivesOneLineAndNoOutput) {
  testing::TempDir dir;
  WriteStage(dir / "in.ply");
  {
    PointSet same;
    same.points.assign(1000, cv::Point3f(1, 2, 3));
    io::WritePointSet(dir / "same.ply", same, io::CloudFormat::kPlyBinary);
    std::ofstream(dir / "empty.xyz") << "# nothing\n";
  }
  const std::vector<testing::RejectedRun> cases = {
      {{dir / "none.ply"}, 3, "none.ply"},
      {{dir / "same.ply"}, 3, "same point"},
      {{dir / "empty.xyz"}, 3, "no points"},
      {{dir / "in.ply", "--crop", "1,2,3"}, 2, "--crop"},
      {{dir / "in.ply", "--no-table"}, 2, "fit_table"},
  };
  testing::ExpectRejected(
      "clean", cases, {"-o", dir / "o.ply", "-q"}, {dir / "o.ply"});
}

}  // namespace
}  // namespace stereocell
