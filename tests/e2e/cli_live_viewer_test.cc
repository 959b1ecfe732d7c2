// `stereocell live --serve` end to end in a browser: the viewer page in
// Debian's chromium (through playwright-core, web/tests/live.mjs) follows
// a live cell over two rendered frames of one stage, empty and then with
// objects on it, and shows them appear.
#include "stereocell/io/file_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace stereocell {
namespace {

// The lines of a frames.jsonl, parsed.
std::vector<nlohmann::json> FrameLines(const std::string& path) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(io::ReadFile(path));
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.push_back(nlohmann::json::parse(line));
  }
  return lines;
}

TEST(CliLive, TheViewerSeesAnObjectAppear) {
  const std::string web = testing::SourceDir() + "/web";
  if (!std::filesystem::exists("/usr/bin/chromium") ||
      !std::filesystem::exists(web + "/node_modules/playwright-core")) {
    GTEST_SKIP() << "needs /usr/bin/chromium and playwright-core in "
                    "web/node_modules (make deps)";
  }
  testing::TempDir dir;
  // One stage rendered twice with the same seed (the same rig and table):
  // frame 0 with no objects, frame 1 with two (on seed 3 live finds none in
  // frame 0 and both, a cylinder and a box, in frame 1). The rendered
  // pairs are raw (distortion, a small rotation between the cameras), so
  // live rectifies them: with --rectified frame 0's table cannot be
  // measured (a plane 51 deg from the axis) and frame 1 is empty.
  for (const auto& [frame, objects] :
       std::vector<std::pair<std::string, std::string>>{{"0", "0"},
                                                        {"1", "2"}}) {
    ASSERT_EQ(testing::RunCli({"synth",
                               "stage",
                               "--objects",
                               objects,
                               "--seed",
                               "3",
                               "-o",
                               dir / ("frames/" + frame),
                               "-q"})
                  .exit_code,
              0);
  }
  // At 0.5 frames a second the page has most likely connected before
  // frame 1 comes; if not, /api/live replays every frame so far in order.
  const auto browser = testing::RunProgram("node",
                                           {web + "/tests/live.mjs",
                                            testing::CliPath(),
                                            dir / "frames/*/left.png",
                                            dir / "frames/*/right.png",
                                            dir / "frames/0/rig.yaml",
                                            dir / "live",
                                            "0.5",
                                            "--shot",
                                            dir / "live.png"});
  ASSERT_EQ(browser.exit_code, 0) << browser.out << browser.err;
  const nlohmann::json r = nlohmann::json::parse(browser.out);
  EXPECT_TRUE(r.at("errors").empty()) << r.dump();

  const std::vector<nlohmann::json> lines =
      FrameLines(dir / "live/frames.jsonl");
  ASSERT_EQ(lines.size(), 2u);
  const nlohmann::json& last = lines[1];
  ASSERT_NE(last.at("status"), "error") << last.dump();
  const std::size_t found = last.at("objects").size();
  EXPECT_GE(found, 1u) << last.dump();

  // Every frame, in order: the empty table, then the objects.
  const nlohmann::json& frames = r.at("frames");
  ASSERT_EQ(frames.size(), 2u) << r.dump();
  EXPECT_EQ(frames[0].at("frame"), 0) << r.dump();
  EXPECT_EQ(frames[0].at("objects"), 0) << r.dump();
  EXPECT_NE(frames[0].at("status"), "error") << r.dump();
  EXPECT_EQ(frames[1].at("frame"), 1) << r.dump();
  EXPECT_EQ(frames[1].at("objects").get<std::size_t>(), found) << r.dump();
  EXPECT_EQ(frames[1].at("status"), last.at("status")) << r.dump();

  // At the end the list, the labels' texts and the solids are frame 1's.
  EXPECT_EQ(r.at("objects_listed").get<std::size_t>(), found) << r.dump();
  EXPECT_EQ(r.at("solids").get<std::size_t>(), found) << r.dump();
  std::vector<std::string> texts;
  for (std::size_t i = 0; i < found; ++i) {
    const nlohmann::json& o = last.at("objects")[i];
    std::ostringstream text;
    text << "#" << i << " " << o.at("class").get<std::string>() << ", "
         << std::lround(o.at("height_mm").get<double>()) << " mm";
    texts.push_back(text.str());
  }
  EXPECT_EQ(r.at("object_texts").get<std::vector<std::string>>(), texts);
  // The 3D view draws the table and the solids on it.
  EXPECT_GT(r.at("non_background_px").get<int>(), 20000) << r.dump();
  // The end of input came after the last frame, and the page says so.
  EXPECT_TRUE(r.at("ended").get<bool>()) << r.dump();
  EXPECT_NE(r.at("status_text").get<std::string>().find("end of input"),
            std::string::npos)
      << r.dump();
  EXPECT_TRUE(std::filesystem::exists(dir / "live.png"));
}

}  // namespace
}  // namespace stereocell
