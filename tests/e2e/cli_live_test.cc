// `stereocell live` over a sequence of real pairs: one JSON line a frame
// with the objects the one-shot `stereocell objects` finds on that pair,
// the latest scene.json, a summary; bad sources give one error line.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <filesystem>
#include <fstream>
#include <sstream>

namespace stereocell {
namespace {
namespace fs = std::filesystem;

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// Three scenes of the real cell (a drill, a cup and a hammer standing),
// played as a sequence.
TEST(CliLive, EachFrameHasTheObjectsOfTheOneShotCommand) {
  STEREOCELL_REQUIRE_DATA(data, "real-tables/lattermann-dev");
  testing::TempDir dir;
  const auto run = testing::RunCli({"live",
                                    "--left",
                                    data + "/[chs]*_upright/*_left_img.png",
                                    "--right",
                                    data + "/[chs]*_upright/*_right_img.png",
                                    "--rig",
                                    data + "/calib.txt",
                                    "--rectified",
                                    "-o",
                                    dir / "live",
                                    "--json",
                                    dir / "summary.json"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json summary = ReadJson(dir / "summary.json");
  EXPECT_EQ(summary["frames"], 3);
  EXPECT_EQ(summary["failed"], 0);
  EXPECT_GT(summary["median_latency_ms"].get<double>(), 0);
  std::ifstream lines(dir / "live/frames.jsonl");
  std::string text;
  int frame = 0;
  while (std::getline(lines, text)) {
    const nlohmann::json line = nlohmann::json::parse(text);
    SCOPED_TRACE(line["source"][0].get<std::string>());
    EXPECT_EQ(line["frame"], frame);
    for (const char* key : {"objects", "stages_ms", "latency_ms", "status"}) {
      EXPECT_TRUE(line.contains(key)) << key;
    }
    EXPECT_GE(line["latency_ms"].get<double>(),
              line["stages_ms"]["objects"].get<double>());
    const auto one = testing::RunCli({"objects",
                                      line["source"][0],
                                      line["source"][1],
                                      "--rig",
                                      data + "/calib.txt",
                                      "--rectified",
                                      "-o",
                                      dir / "one.json",
                                      "--quiet"});
    ASSERT_EQ(one.exit_code, 0) << one.err;
    const nlohmann::json want = ReadJson(dir / "one.json");
    ASSERT_EQ(line["objects"].size(), want["objects"].size());
    for (std::size_t k = 0; k < want["objects"].size(); ++k) {
      EXPECT_EQ(line["objects"][k]["class"], want["objects"][k]["class"]);
      EXPECT_NEAR(line["objects"][k]["height_mm"].get<double>(),
                  want["objects"][k]["height_mm"].get<double>(),
                  0.01);
    }
    ++frame;
  }
  EXPECT_EQ(frame, 3);
  // The latest scene: the last frame's objects.json.
  const nlohmann::json scene = ReadJson(dir / "live/scene.json");
  EXPECT_EQ(scene["frame"], 2);
  EXPECT_EQ(scene["objects"].size(),
            ReadJson(dir / "one.json")["objects"].size());
}

TEST(CliLive, BadSourcesGiveOneErrorLine) {
  STEREOCELL_REQUIRE_DATA(data, "real-tables/lattermann-dev");
  testing::TempDir dir;
  auto live = [&](const std::string& left, const std::string& right) {
    return testing::RunCli({"live",
                            "--left",
                            left,
                            "--right",
                            right,
                            "--rig",
                            data + "/calib.txt",
                            "--rectified",
                            "-o",
                            dir / "live",
                            "--quiet"});
  };
  const auto none = live(dir / "nothing*.png", dir / "nothing*.png");
  EXPECT_EQ(none.exit_code, 3) << none.err;
  EXPECT_EQ(none.err_lines().size(), 1u) << none.err;
  EXPECT_NE(none.err.find("nothing*.png"), std::string::npos) << none.err;
  const auto uneven = live(data + "/cup_*/*_left_img.png",
                           data + "/cup_upright/*_right_img.png");
  EXPECT_EQ(uneven.exit_code, 3) << uneven.err;
  EXPECT_EQ(uneven.err_lines().size(), 1u) << uneven.err;
  EXPECT_NE(uneven.err.find("pair up one to one"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "live"));
}

}  // namespace
}  // namespace stereocell
