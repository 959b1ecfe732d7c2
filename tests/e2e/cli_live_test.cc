// `stereocell live`: over a sequence of real pairs, one JSON line a frame
// with the objects the one-shot `stereocell objects` finds on that pair;
// over videos of rendered stages that change frame by frame, every change
// in the frame it happens, with the true heights; frames dropped when it
// is behind a camera's rate; bad sources give one error line.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace stereocell {
namespace {
namespace fs = std::filesystem;

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::vector<nlohmann::json> ReadLines(const std::string& path) {
  std::vector<nlohmann::json> lines;
  std::ifstream in(path);
  std::string text;
  while (std::getline(in, text)) lines.push_back(nlohmann::json::parse(text));
  return lines;
}

// Four scenes of the real cell (a drill standing, a cup lying, a cup and a
// hammer standing), played as a sequence: the table plane is fitted on the
// first and kept (the same table), so the heights may differ from the
// one-shot command's, which fits each pair's own plane, by that plane's
// scatter; within 5 mm, with the same count and classes. (With the drill's
// plane the lying cup's highlight had come out as a second object.)
TEST(CliLive, EachFrameHasTheObjectsOfTheOneShotCommand) {
  STEREOCELL_REQUIRE_DATA(data, "real-tables/lattermann-dev");
  testing::TempDir dir;
  // What an earlier run left is not taken for this one's.
  fs::create_directories(dir / "live/scenes");
  std::ofstream(dir / "live/pick.json") << "{\"stale\": true}\n";
  std::ofstream(dir / "live/scenes/000009.json") << "{}\n";
  const auto run = testing::RunCli({"live",
                                    "--left",
                                    data + "/[ch]*_[lu]*/*_left_img.png",
                                    "--right",
                                    data + "/[ch]*_[lu]*/*_right_img.png",
                                    "--rig",
                                    data + "/calib.txt",
                                    "--rectified",
                                    "-o",
                                    dir / "live",
                                    "--json",
                                    dir / "summary.json"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json summary = ReadJson(dir / "summary.json");
  EXPECT_EQ(summary["frames"], 4);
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
    EXPECT_EQ(line["table"]["how"], frame == 0 ? "fitted" : "kept");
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
                  5.0);
    }
    ++frame;
  }
  EXPECT_EQ(frame, 4);
  // The latest scene: the last frame's objects.json.
  const nlohmann::json scene = ReadJson(dir / "live/scene.json");
  EXPECT_EQ(scene["frame"], 3);
  EXPECT_EQ(scene["objects"].size(),
            ReadJson(dir / "one.json")["objects"].size());
  // And the pick list of that scene, saying which frame it is of.
  const nlohmann::json picks = ReadJson(dir / "live/pick.json");
  EXPECT_EQ(picks["picks"].size(), scene["objects"].size());
  EXPECT_EQ(picks["frame_index"], 3);
  EXPECT_FALSE(picks.contains("stale"));
  EXPECT_FALSE(fs::exists(dir / "live/scenes"));
}

// A rendered sequence (synth sequence: 4 objects, another put down at
// frame 2, one moved at 4, one taken away at 6), as two lossless videos.
struct Sequence {
  std::string dir;
  nlohmann::json frames;  // sequence.json's
};
Sequence RenderSequence(const std::string& dir,
                        const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"synth",
                                   "sequence",
                                   "-o",
                                   dir,
                                   "--seed",
                                   "1",
                                   "--objects",
                                   "4",
                                   "--quiet"};
  // 960x720 unless the extra arguments size it.
  if (std::find(extra.begin(), extra.end(), "--width") == extra.end()) {
    args.insert(args.end(), {"--width", "960", "--height", "720"});
  }
  args.insert(args.end(), extra.begin(), extra.end());
  const auto run = testing::RunCli(args);
  EXPECT_EQ(run.exit_code, 0) << run.err;
  return {dir, ReadJson(dir + "/sequence.json")["frames"]};
}

// `stereocell live` over the videos of RenderSequence(dir / "seq"), into
// dir / "live", its summary in dir / "summary.json"; `extra` after.
testing::CliResult LiveOnSequence(const testing::TempDir& dir,
                                  const std::vector<std::string>& extra) {
  std::vector<std::string> args = {"live",
                                   "--left-video",
                                   dir / "seq/left.avi",
                                   "--right-video",
                                   dir / "seq/right.avi",
                                   "--rig",
                                   dir / "seq/rig.yaml",
                                   "-o",
                                   dir / "live",
                                   "--json",
                                   dir / "summary.json"};
  args.insert(args.end(), extra.begin(), extra.end());
  return testing::RunCli(args);
}

std::map<std::string, int> Kinds(const nlohmann::json& changes) {
  std::map<std::string, int> n;
  for (const auto& c : changes) ++n[c["kind"].get<std::string>()];
  return n;
}

TEST(CliLive, RenderedVideosGiveEveryChangeInItsFrameWithTheTrueHeights) {
  testing::TempDir dir;
  const Sequence seq = RenderSequence(dir / "seq");
  ASSERT_EQ(seq.frames.size(), 8u);
  const auto run = LiveOnSequence(dir, {"--keep-scenes", "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json summary = ReadJson(dir / "summary.json");
  EXPECT_EQ(summary["frames"], 8);
  EXPECT_EQ(summary["dropped"], 0);
  EXPECT_EQ(summary["failed"], 0);
  const auto lines = ReadLines(dir / "live/frames.jsonl");
  ASSERT_EQ(lines.size(), 8u);
  for (std::size_t f = 0; f < lines.size(); ++f) {
    SCOPED_TRACE("frame " + std::to_string(f));
    const nlohmann::json& line = lines[f];
    EXPECT_EQ(line["frame"], f);
    EXPECT_EQ(line["source"]["video_frame"], f);
    // Every change of the stage, in the frame it happened, and none where
    // nothing changed.
    EXPECT_EQ(Kinds(line.value("changes", nlohmann::json::array())),
              Kinds(seq.frames[f]["changes"]))
        << line.dump();
    // The frame's objects against its truth: all found, the true heights.
    char name[32];
    std::snprintf(name, sizeof name, "%06zu.json", f);
    const std::string scene = dir / ("live/scenes/" + std::string(name));
    std::snprintf(name, sizeof name, "%03zu.json", f);
    const auto eval = testing::RunCli({"eval",
                                       "objects",
                                       scene,
                                       "--truth",
                                       dir / ("seq/truth/" + std::string(name)),
                                       "--json",
                                       dir / "eval.json",
                                       "--quiet"});
    ASSERT_EQ(eval.exit_code, 0) << eval.err;
    const nlohmann::json e = ReadJson(dir / "eval.json");
    EXPECT_EQ(e["recall"], 1.0) << e.dump();
    EXPECT_EQ(e["precision"], 1.0) << e.dump();
    EXPECT_LE(e["max_height_error_mm"].get<double>(), 2.0) << e.dump();
    EXPECT_EQ(line["objects"].size(), seq.frames[f]["objects"]);
    // The table fitted once and kept: nothing moved it.
    EXPECT_EQ(line["table"]["how"], f == 0 ? "fitted" : "kept");
  }
  // The same videos side by side in one file: the same objects.
  {
    cv::VideoCapture l(dir / "seq/left.avi"), r(dir / "seq/right.avi");
    cv::Mat a, b, both;
    ASSERT_TRUE(l.read(a) && r.read(b));
    cv::VideoWriter sbs(dir / "sbs.avi",
                        cv::VideoWriter::fourcc('F', 'F', 'V', '1'),
                        10,
                        cv::Size(2 * a.cols, a.rows));
    ASSERT_TRUE(sbs.isOpened());
    for (int f = 0; f < 3 && !a.empty(); ++f) {
      cv::hconcat(a, b, both);
      sbs.write(both);
      if (!l.read(a) || !r.read(b)) break;
    }
  }
  const auto side = testing::RunCli({"live",
                                     "--side-by-side-video",
                                     dir / "sbs.avi",
                                     "--rig",
                                     dir / "seq/rig.yaml",
                                     "-o",
                                     dir / "sbs",
                                     "--quiet"});
  ASSERT_EQ(side.exit_code, 0) << side.err;
  const auto sbs_lines = ReadLines(dir / "sbs/frames.jsonl");
  ASSERT_EQ(sbs_lines.size(), 3u);
  for (std::size_t f = 0; f < sbs_lines.size(); ++f) {
    EXPECT_EQ(sbs_lines[f]["objects"], lines[f]["objects"]) << f;
  }
}

TEST(CliLive, BehindACamerasRateItDropsFramesAndSaysHowMany) {
  testing::TempDir dir;
  const Sequence seq = RenderSequence(
      dir / "seq", {"--width", "640", "--height", "480", "--frames", "8"});
  // Played as a camera at 100 frames a second: far faster than a frame is
  // worked on, so most are dropped; each line is a frame of the videos, in
  // order, the newest one when the last was done.
  const auto run = LiveOnSequence(dir, {"--fps", "100"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json summary = ReadJson(dir / "summary.json");
  const auto lines = ReadLines(dir / "live/frames.jsonl");
  EXPECT_EQ(summary["frames"], lines.size());
  EXPECT_GE(summary["dropped"].get<int>(), 1);
  EXPECT_EQ(summary["frames"].get<int>() + summary["dropped"].get<int>(), 8);
  EXPECT_NE(
      run.err.find(std::to_string(summary["dropped"].get<int>()) + " dropped"),
      std::string::npos)
      << run.err;
  int last = -1;
  for (const auto& line : lines) {
    EXPECT_GT(line["frame"].get<int>(), last);
    last = line["frame"].get<int>();
  }
  EXPECT_EQ(lines.front()["frame"], 0);
}

// The AVI at `path` cut where the chunk of frame `frames` starts (chunks
// "00dc" / "00db" in its "movi" list): the header still gives the whole
// length, the file holds the first `frames` frames, as a recording that
// stopped, or a camera that stopped delivering, leaves a run.
void CutAviAfterFrames(const std::string& path, int frames) {
  std::string data;
  {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream all;
    all << in.rdbuf();
    data = all.str();
  }
  const std::size_t movi = data.find("movi");
  ASSERT_NE(movi, std::string::npos) << path;
  std::size_t at = movi + 4;
  int seen = 0;
  while (at + 8 <= data.size()) {
    const std::string id = data.substr(at, 4);
    if (id == "00dc" || id == "00db") {
      if (seen == frames) break;
      ++seen;
    }
    const auto* size_bytes =
        reinterpret_cast<const unsigned char*>(data.data() + at + 4);
    const std::size_t size = size_bytes[0] | size_bytes[1] << 8 |
                             size_bytes[2] << 16 |
                             static_cast<std::size_t>(size_bytes[3]) << 24;
    at += 8 + size + (size & 1);
  }
  ASSERT_EQ(seen, frames) << path;
  ASSERT_LT(at, data.size()) << path;
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(data.data(), static_cast<std::streamsize>(at));
}

// A source that stops mid-run (here the right video, cut after 3 of its 6
// frames while its header still says 6; a camera that stops delivering
// takes the same way out): the run ends there with one error line naming
// it, exit 3, and what it wrote stays whole: a line a frame worked on, the
// last frame's scene and pick list, the summary, and no other file.
TEST(CliLive, ASourceThatStopsMidRunEndsItWithWhatWasWrittenWhole) {
  testing::TempDir dir;
  RenderSequence(dir / "seq",
                 {"--width", "640", "--height", "480", "--frames", "6"});
  CutAviAfterFrames(dir / "seq/right.avi", 3);
  const auto run = LiveOnSequence(dir, {"--quiet"});
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_EQ(run.err_lines().size(), 1u) << run.err;
  EXPECT_NE(run.err.find("right.avi' ended after 3 frames"), std::string::npos)
      << run.err;
  const auto lines = ReadLines(dir / "live/frames.jsonl");  // each parses
  ASSERT_EQ(lines.size(), 3u);
  for (std::size_t f = 0; f < lines.size(); ++f) {
    EXPECT_EQ(lines[f]["frame"], f);
  }
  const nlohmann::json summary = ReadJson(dir / "summary.json");
  EXPECT_EQ(summary["frames"], 3);
  EXPECT_NE(summary["ended"].get<std::string>().find("right.avi"),
            std::string::npos);
  EXPECT_EQ(ReadJson(dir / "live/scene.json")["frame"], 2);
  EXPECT_EQ(ReadJson(dir / "live/pick.json")["frame_index"], 2);
  std::vector<std::string> written;
  for (const auto& entry : fs::directory_iterator(dir / "live")) {
    written.push_back(entry.path().filename().string());
  }
  std::sort(written.begin(), written.end());
  EXPECT_EQ(
      written,
      (std::vector<std::string>{"frames.jsonl", "pick.json", "scene.json"}));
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
  // Cameras that do not open; videos of different lengths or sizes; two
  // sources at once, or none.
  auto sources = [&](const std::vector<std::string>& source) {
    std::vector<std::string> args = {"live"};
    args.insert(args.end(), source.begin(), source.end());
    for (const std::string& a : std::vector<std::string>{"--rig",
                                                         data + "/calib.txt",
                                                         "--rectified",
                                                         "-o",
                                                         dir / "live",
                                                         "--quiet"}) {
      args.push_back(a);
    }
    return testing::RunCli(args);
  };
  const auto cameras = sources({"--left-device", "97", "--right-device", "98"});
  EXPECT_EQ(cameras.exit_code, 3) << cameras.err;
  EXPECT_EQ(cameras.err_lines().size(), 1u) << cameras.err;
  EXPECT_NE(cameras.err.find("camera device 97"), std::string::npos)
      << cameras.err;
  RenderSequence(dir / "a",
                 {"--width", "640", "--height", "480", "--frames", "3"});
  RenderSequence(dir / "b",
                 {"--width", "640", "--height", "480", "--frames", "2"});
  RenderSequence(dir / "c",
                 {"--width", "320", "--height", "240", "--frames", "3"});
  const auto lengths = sources({"--left-video",
                                dir / "a/left.avi",
                                "--right-video",
                                dir / "b/right.avi"});
  EXPECT_EQ(lengths.exit_code, 3) << lengths.err;
  EXPECT_EQ(lengths.err_lines().size(), 1u) << lengths.err;
  EXPECT_NE(lengths.err.find("has 3 frames but"), std::string::npos)
      << lengths.err;
  const auto sizes = sources({"--left-video",
                              dir / "a/left.avi",
                              "--right-video",
                              dir / "c/right.avi"});
  EXPECT_EQ(sizes.exit_code, 3) << sizes.err;
  EXPECT_EQ(sizes.err_lines().size(), 1u) << sizes.err;
  EXPECT_NE(sizes.err.find("is 640x480 but"), std::string::npos) << sizes.err;
  const auto missing = sources(
      {"--left-video", dir / "none.avi", "--right-video", dir / "a/right.avi"});
  EXPECT_EQ(missing.exit_code, 3) << missing.err;
  EXPECT_NE(missing.err.find("none.avi"), std::string::npos) << missing.err;
  const auto two = sources({"--left-video",
                            dir / "a/left.avi",
                            "--right-video",
                            dir / "a/right.avi",
                            "--left",
                            data + "/cup_upright/*_left_img.png",
                            "--right",
                            data + "/cup_upright/*_right_img.png"});
  EXPECT_EQ(two.exit_code, 2) << two.err;
  EXPECT_EQ(two.err_lines().size(), 1u) << two.err;
  const auto no_source = sources({});
  EXPECT_EQ(no_source.exit_code, 2) << no_source.err;
  EXPECT_EQ(no_source.err_lines().size(), 1u) << no_source.err;
  EXPECT_FALSE(fs::exists(dir / "live"));
}

}  // namespace
}  // namespace stereocell
