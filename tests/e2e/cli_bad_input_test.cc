// Bad input over every command, one table: missing, empty, truncated and
// corrupt images, clouds, disparity maps, rigs and JSON files; the wrong
// format under the right extension; pairs of different sizes; 1 x 1 and
// huge images; NaN coordinates, clouds of one repeated point and of a
// line; no board, a sub-grid of the board, one view, a large noise image;
// a disparity range wider than the image; YAML and JSON nested 50 000
// deep. These are the inputs on which OpenCV 4.6 and Open3D 0.16 crash,
// hang, allocate gigabytes or answer garbage. Each case must give one
// error line naming the file or the setting, its exit code (3 bad input or
// I/O, 2 usage), no output left behind; and no input is ever modified.
#include "stereocell/io/file_util.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <array>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

namespace stereocell {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

void Write(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

std::uint32_t Crc32(const std::string& bytes) {
  std::uint32_t c = 0xffffffffu;
  for (unsigned char b : bytes) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return ~c;
}

std::string BigEndian(std::uint32_t v) {
  return {static_cast<char>(v >> 24),
          static_cast<char>(v >> 16),
          static_cast<char>(v >> 8),
          static_cast<char>(v)};
}

// A small real PNG whose header claims `w` x `h` pixels (CRC fixed).
std::string PngClaiming(const std::string& real,
                        std::uint32_t w,
                        std::uint32_t h) {
  std::string png = Slurp(real);
  const std::string chunk =
      "IHDR" + BigEndian(w) + BigEndian(h) + png.substr(24, 5);
  png.replace(12, 17, chunk);
  png.replace(29, 4, BigEndian(Crc32(chunk)));
  return png;
}

struct Case {
  std::vector<std::string> args;
  int exit_code;
  std::string names;
};

TEST(CliBadInput, EveryCommandGivesOneLineItsExitCodeAndNoOutput) {
  testing::TempDir dir;
  const std::string in = dir / "in";
  fs::create_directories(in);
  ASSERT_TRUE(testing::SynthRun(in + "/stage", in + "/run", 320, 240, 2));
  const std::string l = in + "/stage/left.png", r = in + "/stage/right.png";
  const std::string rig = in + "/stage/rig.yaml";
  for (const char* e :
       {"empty.png", "empty.ply", "empty.pfm", "empty.yaml", "empty.json"}) {
    Write(in + "/" + e, "");
  }
  const std::string png = Slurp(l);
  Write(in + "/trunc.png", png.substr(0, png.size() / 3));
  Write(in + "/text.png", "hello, not an image\n");
  Write(in + "/text.ply", "hello, not a cloud\n");
  Write(in + "/png.pfm", png);
  Write(in + "/huge.png", PngClaiming(l, 30000, 30000));
  cv::imwrite(in + "/one.png", cv::Mat(1, 1, CV_8UC3, cv::Scalar(0, 0, 0)));
  cv::imwrite(in + "/small.png",
              cv::Mat(100, 120, CV_8UC3, cv::Scalar(9, 9, 9)));
  cv::imwrite(in + "/grey1.png",
              cv::Mat(240, 320, CV_8UC3, cv::Scalar(128, 128, 128)));
  const std::string yaml = Slurp(rig);
  Write(in + "/trunc.yaml", yaml.substr(0, yaml.size() / 3));
  Write(in + "/junk.json", "{\"matcher\": [1, 2");
  Write(in + "/wrong.json", "{\"matcher\": 5}");
  Write(in + "/trunc.pfm", "Pf\n100 100\n-1\n1234");
  Write(in + "/trunc.ply",
        "ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty "
        "float x\nproperty float y\nproperty float z\nend_header\n1234");
  Write(
      in + "/short.pcd",
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
      "COUNT 1 1 1\nWIDTH 100\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 100\n"
      "DATA ascii\n0 0 0\n1 2 3\n");
  std::string same =
      "ply\nformat ascii 1.0\nelement vertex 200000\nproperty "
      "float x\nproperty float y\nproperty float z\nend_header\n";
  for (int i = 0; i < 200000; ++i) same += "1 2 3\n";
  Write(in + "/same.ply", same);
  Write(in + "/nan.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty "
        "float y\nproperty float z\nend_header\nnan 0 0\ninf 1 1\n0 0 -inf\n");
  std::string line =
      "ply\nformat ascii 1.0\nelement vertex 2000\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  for (int i = 0; i < 2000; ++i) {
    line += std::to_string(i * 0.5) + " " + std::to_string(i * 0.25) + " 600\n";
  }
  Write(in + "/line.ply", line);
  // A 9x6 board drawn three times, and noise as large as a camera's image
  // (OpenCV's classic detector alone ran for minutes on it).
  ASSERT_EQ(testing::RunCli({"synth",
                             "boards",
                             "-o",
                             in + "/boards",
                             "--views",
                             "3",
                             "--width",
                             "320",
                             "--height",
                             "240",
                             "--quiet"})
                .exit_code,
            0);
  cv::Mat noise(1500, 2000, CV_8UC1);
  cv::randu(noise, 0, 256);
  cv::imwrite(in + "/noise.png", noise);
  // A JPEG cut short (OpenCV decodes it full size, grey-filled, with only
  // a warning), and a pair 63 px wide for 64 disparities.
  std::vector<unsigned char> jpeg;
  cv::imencode(".jpg", cv::imread(l), jpeg);
  Write(in + "/trunc.jpg",
        std::string(jpeg.begin(), jpeg.begin() + jpeg.size() / 3));
  cv::imwrite(in + "/l63.png", cv::imread(l)(cv::Rect(0, 0, 63, 240)));
  cv::imwrite(in + "/r63.png", cv::imread(r)(cv::Rect(0, 0, 63, 240)));
  Write(in + "/even.json",
        R"({"matcher": "opencv-sgbm", "settings": {"block_size": 4}})");
  // 50 000 levels of nesting in 100 KB: OpenCV's YAML parser and
  // nlohmann's printer recurse and crash on it.
  const std::string deep(50000, '['), undeep(50000, ']');
  Write(in + "/deep.yaml", "%YAML:1.0\nM1: " + deep + undeep + "\n");
  Write(in + "/deep.json", "{\"matcher\": " + deep + undeep + "}");
  fs::create_directories(in + "/nodata");
  const std::string fuzzed = testing::SourceDir() +
                             "/tests/fuzz/regressions/rig_yaml/"
                             "length-error-in-opencv-parser.yaml";

  // Every input as it was, to check none is touched.
  std::map<std::string, std::string> before;
  for (const auto& e : fs::recursive_directory_iterator(in)) {
    if (e.is_regular_file()) before[e.path()] = Slurp(e.path());
  }
  const std::string out = dir / "out";
  const std::vector<Case> cases = {
      // Images.
      {{"disparity", in + "/missing.png", r, "-o", out + "/d.pfm"},
       3,
       "missing.png"},
      {{"disparity", in + "/empty.png", r, "-o", out + "/d.pfm"},
       3,
       "empty.png"},
      {{"disparity", in + "/trunc.png", r, "-o", out + "/d.pfm"},
       3,
       "trunc.png"},
      {{"disparity", in + "/text.png", r, "-o", out + "/d.pfm"}, 3, "text.png"},
      {{"disparity", in + "/huge.png", in + "/huge.png", "-o", out + "/d.pfm"},
       3,
       "30000"},
      {{"disparity", in + "/one.png", in + "/one.png", "-o", out + "/d.pfm"},
       3,
       "one.png"},
      {{"disparity", l, in + "/small.png", "-o", out + "/d.pfm"},
       3,
       "small.png"},
      {{"disparity", l, r, "--num-disparities", "512", "-o", out + "/d.pfm"},
       2,
       "narrower than the image"},
      {{"rectify", l, r, "--rig", in + "/trunc.yaml", "-o", out},
       3,
       "trunc.yaml"},
      {{"rectify", l, r, "--rig", in + "/empty.yaml", "-o", out},
       3,
       "empty.yaml"},
      {{"rectify", l, r, "--rig", fuzzed, "-o", out}, 3, "length-error"},
      {{"rectify", l, r, "--rig", in + "/deep.yaml", "-o", out},
       3,
       "deep.yaml': nests 50000 levels deep"},
      {{"disparity", in + "/trunc.jpg", r, "-o", out + "/d.pfm"},
       3,
       "trunc.jpg"},
      {{"disparity",
        in + "/l63.png",
        in + "/r63.png",
        "--matcher",
        "opencv-sgbm3way",
        "--num-disparities",
        "64",
        "-o",
        out + "/d.pfm"},
       2,
       "narrower than the image (63 px)"},
      {{"disparity",
        l,
        r,
        "--matcher-config",
        in + "/even.json",
        "-o",
        out + "/d.pfm"},
       2,
       "block_size = 4"},
      {{"disparity",
        l,
        r,
        "--matcher-config",
        in + "/deep.json",
        "-o",
        out + "/d.pfm"},
       3,
       "deep.json': nests"},
      {{"rectify",
        in + "/small.png",
        in + "/small.png",
        "--rig",
        rig,
        "-o",
        out},
       3,
       "small.png"},
      {{"disparity",
        l,
        r,
        "--matcher-config",
        in + "/junk.json",
        "-o",
        out + "/d.pfm"},
       3,
       "junk.json"},
      {{"disparity",
        l,
        r,
        "--matcher-config",
        in + "/wrong.json",
        "-o",
        out + "/d.pfm"},
       3,
       "wrong.json"},
      // Disparity maps and clouds.
      {{"cloud",
        l,
        "--disparity",
        in + "/empty.pfm",
        "--rig",
        rig,
        "-o",
        out + "/c.ply"},
       3,
       "empty.pfm"},
      {{"cloud",
        l,
        "--disparity",
        in + "/trunc.pfm",
        "--rig",
        rig,
        "-o",
        out + "/c.ply"},
       3,
       "trunc.pfm"},
      {{"cloud",
        l,
        "--disparity",
        in + "/png.pfm",
        "--rig",
        rig,
        "-o",
        out + "/c.ply"},
       3,
       "png.pfm"},
      {{"clean", in + "/empty.ply", "-o", out + "/c.ply"}, 3, "empty.ply"},
      {{"clean", in + "/trunc.ply", "-o", out + "/c.ply"}, 3, "trunc.ply"},
      {{"clean", in + "/text.ply", "-o", out + "/c.ply"}, 3, "text.ply"},
      {{"clean", in + "/short.pcd", "-o", out + "/c.ply"}, 3, "short.pcd"},
      {{"clean",
        in + "/same.ply",
        "--voxel-mm",
        "2",
        "--outlier-neighbours",
        "20",
        "-o",
        out + "/c.ply"},
       3,
       "same.ply"},
      {{"clean", in + "/nan.ply", "-o", out + "/c.ply"}, 3, "nan.ply"},
      {{"clean",
        in + "/same.ply",
        "--radius-points",
        "5",
        "-o",
        out + "/c.ply"},
       3,
       "same.ply"},
      {{"clean", in + "/line.ply", "-o", out + "/c.ply"},
       3,
       "line.ply': no plane facing the cameras"},
      {{"cubes", in + "/same.ply", "-o", out + "/c.json"}, 3, "same.ply"},
      {{"cubes", in + "/nan.ply", "-o", out + "/c.json"}, 3, "nan.ply"},
      // Objects, scene, cubes, plans.
      {{"objects",
        in + "/one.png",
        in + "/one.png",
        "--rig",
        rig,
        "-o",
        out + "/o.json"},
       3,
       "one.png"},
      {{"objects",
        l,
        r,
        "--rig",
        rig,
        "--stage-distance-mm",
        "5",
        "-o",
        out + "/o.json"},
       2,
       "no disparity"},
      {{"scene", in + "/empty.json", "-o", out}, 3, "empty.json"},
      {{"scene", in + "/junk.json", "-o", out}, 3, "junk.json"},
      {{"assemble", in + "/empty.json", "-o", out + "/p.json"},
       3,
       "empty.json"},
      {{"assemble", in + "/wrong.json", "-o", out + "/p.json"},
       3,
       "wrong.json"},
      {{"eval",
        "objects",
        in + "/junk.json",
        "--truth",
        in + "/junk.json",
        "--json",
        out + "/e.json"},
       3,
       "junk.json"},
      // Calibration, capture, the chain, the viewer, the tuner, the benchmark.
      {{"calibrate",
        "--left",
        in + "/grey*.png",
        "--right",
        in + "/grey*.png",
        "--board",
        "9x6",
        "--square-mm",
        "25",
        "-o",
        out + "/rig.yaml"},
       3,
       "no 9x6 chessboard"},
      {{"calibrate",
        "--left",
        in + "/noise.png",
        "--right",
        in + "/noise.png",
        "--board",
        "9x6",
        "--square-mm",
        "25",
        "-o",
        out + "/rig.yaml"},
       3,
       "no 9x6 chessboard"},
      // A sub-grid of the board is not the board.
      {{"calibrate",
        "--left",
        in + "/boards/left_*.png",
        "--right",
        in + "/boards/right_*.png",
        "--board",
        "7x4",
        "--square-mm",
        "25",
        "-o",
        out + "/rig.yaml"},
       3,
       "no 7x4 chessboard"},
      // One view gives a confident, wrong rig: refused.
      {{"calibrate",
        "--left",
        in + "/boards/left_01.png",
        "--right",
        in + "/boards/right_01.png",
        "--board",
        "9x6",
        "--square-mm",
        "25",
        "-o",
        out + "/rig.yaml"},
       3,
       "at least 3 are needed"},
      {{"capture",
        "--left-video",
        in + "/text.png",
        "--right-video",
        in + "/text.png",
        "-o",
        out},
       3,
       "text.png"},
      {{"run", l, in + "/small.png", "--rig", rig, "-o", out}, 3, "small.png"},
      {{"run", l, r, "--rig", in + "/trunc.yaml", "-o", out}, 3, "trunc.yaml"},
      {{"run",
        l,
        r,
        "--rig",
        rig,
        "--matcher-config",
        in + "/junk.json",
        "-o",
        out},
       3,
       "junk.json"},
      {{"serve", in + "/empty.json"}, 3, "empty.json"},
      {{"tune", in + "/one.png", in + "/one.png", "-o", out + "/t.json"},
       3,
       "one.png"},
      {{"bench",
        "--data",
        in + "/nodata",
        "--matchers",
        "sgm",
        "--json",
        out + "/b.json"},
       3,
       "nodata"},
  };
  int clean = 0;
  for (const Case& c : cases) {
    std::vector<std::string> args = c.args;
    args.push_back("--quiet");
    const testing::CliResult run = testing::RunCli(args);
    std::string what;
    for (const auto& a : c.args)
      what += a.substr(a.find_last_of('/') + 1) + " ";
    SCOPED_TRACE(what);
    const bool ok =
        run.exit_code == c.exit_code && run.err_lines().size() == 1 &&
        run.err.find(c.names) != std::string::npos && !fs::exists(out);
    EXPECT_EQ(run.exit_code, c.exit_code) << run.err;
    EXPECT_EQ(run.err_lines().size(), 1u) << run.err;
    EXPECT_NE(run.err.find(c.names), std::string::npos) << run.err;
    EXPECT_FALSE(fs::exists(out)) << "left output behind";
    fs::remove_all(out);
    clean += ok ? 1 : 0;
  }
  std::printf(
      "%d of %zu bad inputs give one clean error line\n", clean, cases.size());
  for (const auto& [path, bytes] : before) {
    EXPECT_EQ(Slurp(path), bytes) << path << " was modified";
  }
}

}  // namespace
}  // namespace stereocell
