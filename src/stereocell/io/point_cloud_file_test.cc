#include "stereocell/io/point_cloud_file.h"

#include "stereocell/core/error.h"

#include <gtest/gtest.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/io/PointCloudIO.h>

#include "tests/testing/cli_runner.h"
#include "tests/testing/testing.h"
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

namespace stereocell::io {
namespace {

// Random points in a working volume, a few non-finite ones among them.
PointSet RandomCloud(int n, uint64_t seed) {
  cv::RNG rng(seed);
  PointSet c;
  for (int i = 0; i < n; ++i) {
    c.points.emplace_back(rng.uniform(-400.f, 400.f),
                          rng.uniform(-300.f, 300.f),
                          rng.uniform(200.f, 900.f));
    c.colours.emplace_back(
        rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256));
  }
  c.points[3].x = std::numeric_limits<float>::quiet_NaN();
  c.points[7].z = std::numeric_limits<float>::infinity();
  return c;
}

// The finite points of `c`, in order.
PointSet Finite(const PointSet& c) {
  PointSet out;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const cv::Point3f& p = c.points[i];
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) {
      out.points.push_back(p);
      out.colours.push_back(c.colours[i]);
    }
  }
  return out;
}

const std::vector<std::pair<std::string, CloudFormat>> kFormats = {
    {"c.ply", CloudFormat::kPlyBinary},
    {"a.ply", CloudFormat::kPlyAscii},
    {"c.xyz", CloudFormat::kXyz},
    {"c.pcd", CloudFormat::kPcdBinary},
    {"a.pcd", CloudFormat::kPcdAscii}};

TEST(PointCloudFile, EveryFormatRoundTripsExactly) {
  testing::TempDir dir;
  const PointSet cloud = RandomCloud(500, 1);
  const PointSet expected = Finite(cloud);
  for (const auto& [name, format] : kFormats) {
    EXPECT_EQ(WritePointSet(dir / name, cloud, format), expected.size());
    std::size_t dropped = 99;
    const PointSet back = ReadPointSet(dir / name, &dropped);
    EXPECT_EQ(dropped, 0u) << name;
    ASSERT_EQ(back.size(), expected.size()) << name;
    ASSERT_EQ(back.colours.size(), expected.size()) << name;
    for (std::size_t i = 0; i < back.size(); ++i) {
      ASSERT_EQ(back.points[i], expected.points[i]) << name << " " << i;
      ASSERT_EQ(back.colours[i], expected.colours[i]) << name << " " << i;
    }
  }
}

// Open3D reads our files and gets the same points (and colours where its
// reader takes them; its .xyz reader takes x y z only).
TEST(PointCloudFile, Open3dReadsTheSamePoints) {
  testing::TempDir dir;
  const PointSet cloud = RandomCloud(300, 2);
  const PointSet expected = Finite(cloud);
  for (const auto& [name, format] : kFormats) {
    WritePointSet(dir / name, cloud, format);
    open3d::geometry::PointCloud o3d;
    ASSERT_TRUE(open3d::io::ReadPointCloud(dir / name, o3d)) << name;
    ASSERT_EQ(o3d.points_.size(), expected.size()) << name;
    // Binary: the same floats; text: the shortest decimal that gives our
    // float back, which Open3D parses as a double (within 1e-4 mm).
    const bool text = format == CloudFormat::kPlyAscii ||
                      format == CloudFormat::kXyz ||
                      format == CloudFormat::kPcdAscii;
    const double tolerance = text ? 1e-4 : 0.0;
    for (std::size_t i = 0; i < expected.size(); ++i) {
      const cv::Point3f& p = expected.points[i];
      ASSERT_NEAR(o3d.points_[i].x(), p.x, tolerance) << name << i;
      ASSERT_NEAR(o3d.points_[i].y(), p.y, tolerance) << name << i;
      ASSERT_NEAR(o3d.points_[i].z(), p.z, tolerance) << name << i;
    }
    if (format == CloudFormat::kXyz) continue;
    ASSERT_EQ(o3d.colors_.size(), expected.size()) << name;
    for (std::size_t i = 0; i < expected.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(std::lround(o3d.colors_[i][k] * 255.0),
                  expected.colours[i][k])
            << name << " " << i;
      }
    }
  }
}

// Open3D writes, we read: a cloud from the other side.
TEST(PointCloudFile, ReadsWhatOpen3dWrites) {
  testing::TempDir dir;
  open3d::geometry::PointCloud o3d;
  for (int i = 0; i < 50; ++i) {
    o3d.points_.emplace_back(i * 1.5, -i * 0.25, 500.0 + i);
    o3d.colors_.emplace_back(i / 50.0, 0.5, 1.0 - i / 50.0);
  }
  for (const char* name : {"o.ply", "o.pcd"}) {
    for (bool ascii : {false, true}) {
      open3d::io::WritePointCloudOption option;
      option.write_ascii =
          ascii ? open3d::io::WritePointCloudOption::IsAscii::Ascii
                : open3d::io::WritePointCloudOption::IsAscii::Binary;
      ASSERT_TRUE(open3d::io::WritePointCloud(dir / name, o3d, option));
      const PointSet back = ReadPointSet(dir / name);
      ASSERT_EQ(back.size(), 50u) << name << ascii;
      ASSERT_TRUE(back.has_colours()) << name << ascii;
      for (std::size_t i = 0; i < 50; ++i) {
        EXPECT_NEAR(back.points[i].x, o3d.points_[i].x(), 1e-4) << name;
        EXPECT_NEAR(back.points[i].z, o3d.points_[i].z(), 1e-4) << name;
        EXPECT_NEAR(back.colours[i][0], o3d.colors_[i][0] * 255.0, 1.0) << name;
      }
    }
  }
}

// Bad files: one clear error naming the file, no huge allocation.
TEST(PointCloudFile, BadFilesNameTheFileAndTheFault) {
  testing::TempDir dir;
  const PointSet cloud = RandomCloud(100, 3);
  WritePointSet(dir / "good.ply", cloud, CloudFormat::kPlyBinary);
  std::string good;
  {
    std::ifstream in(dir / "good.ply", std::ios::binary);
    good.assign(std::istreambuf_iterator<char>(in), {});
  }
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name, std::ios::binary) << text;
    return dir / name;
  };
  struct Case {
    std::string name, text, expected;
  };
  const std::string huge =
      "ply\nformat binary_little_endian 1.0\nelement vertex 999999999999\n"
      "property float x\nproperty float y\nproperty float z\nend_header\n"
      "0123456789ab";
  const std::vector<Case> cases = {
      {"trunc.ply", good.substr(0, good.size() - 40), "truncated"},
      {"huge.ply", huge, "truncated"},
      {"noheader.ply", "ply\nformat ascii 1.0\n", "end_header"},
      {"notply.ply", "PK\x03\x04 zip", "not a PLY"},
      {"noxyz.ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float a\n"
       "end_header\n1\n",
       "x, y, z"},
      {"text.ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
       "property float y\nproperty float z\nend_header\n1 two 3\n",
       "not a number"},
      {"bad.xyz", "1 2 3\n4 5\n", "line 2"},
      {"bad.pcd", "VERSION 0.7\nFIELDS x y z\n", "not a PCD"},
      {"trunc.pcd",
       "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nPOINTS 1000000\n"
       "DATA binary\n0123",
       "truncated"},
      {"empty.ply", "", "empty"},
  };
  for (const Case& c : cases) {
    const std::string path = write(c.name, c.text);
    try {
      ReadPointSet(path);
      ADD_FAILURE() << c.name << " was accepted";
    } catch (const InvalidInput& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(c.name), std::string::npos) << what;
      EXPECT_NE(what.find(c.expected), std::string::npos) << what;
    }
  }
  EXPECT_THROW(ReadPointSet(write("big.ply",
                                  "ply\nformat binary_big_endian 1.0\n"
                                  "element vertex 0\nend_header\n")),
               Unsupported);
  EXPECT_THROW(ReadPointSet(dir / "c.obj"), InvalidConfiguration);
}

TEST(PointCloudFile, NonFinitePointsAreDroppedAndCounted) {
  testing::TempDir dir;
  const std::string path = dir / "n.xyz";
  std::ofstream(path) << "1 2 3\nnan 2 3\n4 inf 6\n7 8 9\n";
  std::size_t dropped = 0;
  const PointSet c = ReadPointSet(path, &dropped);
  EXPECT_EQ(c.size(), 2u);
  EXPECT_EQ(dropped, 2u);
  EXPECT_FALSE(c.has_colours());
}

// three.js's PLYLoader (npm `three`, what the viewer reads clouds with)
// reads our binary and ASCII PLY with the same points and colours.
TEST(PointCloudFile, ThreeJsPlyLoaderReadsTheSamePoints) {
  const std::string script = testing::SourceDir() + "/web/tests/ply_reader.mjs";
  if (std::system("command -v node >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "node not found (make deps installs it)";
  }
  if (!std::filesystem::exists(testing::SourceDir() +
                               "/web/node_modules/three/package.json")) {
    GTEST_SKIP() << "web/node_modules/three missing (make deps installs it)";
  }
  testing::TempDir dir;
  const PointSet cloud = Finite(RandomCloud(2000, 11));
  {
    std::ofstream expected(dir / "expected.txt");
    char line[128];
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const cv::Point3f& p = cloud.points[i];
      std::snprintf(line,
                    sizeof line,
                    "%.9g %.9g %.9g %d %d %d\n",
                    p.x,
                    p.y,
                    p.z,
                    cloud.colours[i][0],
                    cloud.colours[i][1],
                    cloud.colours[i][2]);
      expected << line;
    }
  }
  for (const CloudFormat format :
       {CloudFormat::kPlyBinary, CloudFormat::kPlyAscii}) {
    const std::string ply = dir / "cloud.ply";
    WritePointSet(ply, cloud, format);
    const testing::CliResult r =
        testing::RunProgram("node", {script, ply, dir / "expected.txt"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find(std::to_string(cloud.size()) + " vertices agree"),
              std::string::npos)
        << r.out;
  }
}

}  // namespace
}  // namespace stereocell::io
