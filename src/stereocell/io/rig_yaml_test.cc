#include "stereocell/io/rig_yaml.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>

#include "tests/testing/testing.h"
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace stereocell::io {
namespace {

StereoRig ExampleRig() {
  StereoRig rig;
  rig.source = "test";
  rig.image_size = {640, 480};
  rig.left.camera_matrix = {530.1, 0, 320.5, 0, 529.7, 241.2, 0, 0, 1};
  rig.left.distortion = (cv::Mat_<double>(1, 5) << -0.28, 0.09, 1e-3, -2e-4, 0);
  rig.right.camera_matrix = {531.4, 0, 318.2, 0, 531.0, 238.9, 0, 0, 1};
  rig.right.distortion = (cv::Mat_<double>(1, 5) << -0.27, 0.08, 0, 1e-4, 0.01);
  cv::Rodrigues(cv::Vec3d(0.01, -0.02, 0.005), rig.right_from_left_rotation);
  rig.right_from_left_translation_mm = {-60.0, 0.3, -0.2};
  rig.has_rectification = true;
  Rectification& r = rig.rectification;
  cv::Rect roi1, roi2;
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(rig.left.camera_matrix,
                    rig.left.distortion,
                    rig.right.camera_matrix,
                    rig.right.distortion,
                    rig.image_size,
                    rig.right_from_left_rotation,
                    rig.right_from_left_translation_mm,
                    R1,
                    R2,
                    P1,
                    P2,
                    Q,
                    cv::CALIB_ZERO_DISPARITY,
                    0,
                    rig.image_size,
                    &roi1,
                    &roi2);
  r.rect_left_from_left = cv::Matx33d(R1);
  r.rect_right_from_right = cv::Matx33d(R2);
  r.projection_left = cv::Matx34d(P1);
  r.projection_right = cv::Matx34d(P2);
  r.disparity_to_depth = cv::Matx44d(Q);
  r.valid_roi_left = roi1;
  r.valid_roi_right = roi2;
  return rig;
}

TEST(RigYaml, RoundTripKeepsEveryField) {
  testing::TempDir dir;
  const StereoRig rig = ExampleRig();
  WriteRigYaml(dir / "rig.yaml", rig);
  const StereoRig back = ReadRigYaml(dir / "rig.yaml");
  EXPECT_EQ(back.image_size, rig.image_size);
  EXPECT_LT(cv::norm(back.left.camera_matrix - rig.left.camera_matrix), 1e-9);
  EXPECT_LT(cv::norm(back.right.distortion, rig.right.distortion), 1e-12);
  EXPECT_LT(
      cv::norm(back.right_from_left_rotation - rig.right_from_left_rotation),
      1e-12);
  EXPECT_LT(cv::norm(back.right_from_left_translation_mm -
                     rig.right_from_left_translation_mm),
            1e-12);
  ASSERT_TRUE(back.has_rectification);
  EXPECT_LT(cv::norm(back.rectification.disparity_to_depth -
                     rig.rectification.disparity_to_depth),
            1e-9);
  EXPECT_EQ(back.rectification.valid_roi_left,
            rig.rectification.valid_roi_left);
  EXPECT_EQ(back.source, "test");
  EXPECT_NEAR(back.rectification.baseline_mm(), rig.baseline_mm(), 1e-9);
}

TEST(RigYaml, UsesOpenCvStereoCalibKeyNames) {
  testing::TempDir dir;
  WriteRigYaml(dir / "rig.yaml", ExampleRig());
  cv::FileStorage fs(dir / "rig.yaml", cv::FileStorage::READ);
  for (const char* key :
       {"M1", "D1", "M2", "D2", "R", "T", "R1", "R2", "P1", "P2", "Q"}) {
    cv::Mat m;
    fs[key] >> m;
    EXPECT_FALSE(m.empty()) << key;
  }
  EXPECT_EQ(static_cast<int>(fs["version"]), kRigFileVersion);
  EXPECT_EQ(static_cast<std::string>(fs["units"]), "mm");
}

void ExpectInvalid(const std::string& path, const std::string& needle) {
  try {
    ReadRigYaml(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const InvalidInput& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find(needle), std::string::npos) << message;
  }
}

TEST(RigYaml, BadFilesAreRejectedNamingFileAndKey) {
  testing::TempDir dir;
  WriteRigYaml(dir / "rig.yaml", ExampleRig());
  const std::string good = ReadFile(dir / "rig.yaml");

  WriteFileAtomically(dir / "garbage.yaml", "%YAML:1.0\n: : [ {\n");
  ExpectInvalid(dir / "garbage.yaml", "not a valid rig file");

  std::string no_m2 = good;
  no_m2.replace(no_m2.find("M2:"), 3, "X2:");
  WriteFileAtomically(dir / "no_m2.yaml", no_m2);
  ExpectInvalid(dir / "no_m2.yaml", "missing key 'M2'");

  WriteFileAtomically(dir / "truncated.yaml", good.substr(0, good.size() / 3));
  EXPECT_THROW(ReadRigYaml(dir / "truncated.yaml"), InvalidInput);

  StereoRig zero = ExampleRig();
  zero.left.camera_matrix(0, 0) = 0;  // bypass Write's check via FileStorage
  {
    cv::FileStorage fs(dir / "zero_f.yaml", cv::FileStorage::WRITE);
    fs << "image_width" << 640 << "image_height" << 480;
    fs << "M1" << cv::Mat(zero.left.camera_matrix) << "D1"
       << zero.left.distortion;
    fs << "M2" << cv::Mat(zero.right.camera_matrix) << "D2"
       << zero.right.distortion;
    fs << "R" << cv::Mat(zero.right_from_left_rotation) << "T"
       << cv::Mat(zero.right_from_left_translation_mm);
  }
  ExpectInvalid(dir / "zero_f.yaml", "focal length must be positive");

  std::string newer = good;
  newer.replace(newer.find("version: 1"), 10, "version: 9");
  WriteFileAtomically(dir / "newer.yaml", newer);
  ExpectInvalid(dir / "newer.yaml", "newer than this build reads");
}

// OpenCV's parser recurses and crashes on deep nesting (at about 50 000
// levels); every form of it, 100 KB or less, is a clean error, while the
// rig written as XML and JSON by OpenCV itself still reads.
TEST(RigYaml, DeepNestingIsAnErrorNotACrash) {
  testing::TempDir dir;
  const int n = 50000;
  auto repeat = [](const std::string& s, int k) {
    std::string out;
    for (int i = 0; i < k; ++i) out += s;
    return out;
  };
  const std::vector<std::pair<std::string, std::string>> forms = {
      {"flow.yaml", "%YAML:1.0\nM1: " + repeat("[", n) + repeat("]", n)},
      {"spaced.yaml",
       "%YAML:1.0\nM1: " + repeat("[ ", n) + "1" + repeat("]", n)},
      {"map.yaml",
       "%YAML:1.0\nM1: " + repeat("{a: ", n) + "1" + repeat("}", n)},
      {"items.yaml", "%YAML:1.0\nM1: " + repeat("- ", n) + "1\n"},
      {"deep.xml",
       "<?xml version=\"1.0\"?>\n<opencv_storage>\n" + repeat("<a>", n) +
           repeat("</a>", n) + "</opencv_storage>\n"},
      {"deep.json", "{\"M1\": " + repeat("[", n) + repeat("]", n) + "}"},
  };
  for (const auto& [name, text] : forms) {
    WriteFileAtomically(dir / name, text);
    ExpectInvalid(dir / name, "levels deep");
  }
  WriteFileAtomically(dir / "big.yaml",
                      "%YAML:1.0\n" + repeat("# padding\n", 120000));
  ExpectInvalid(dir / "big.yaml", "at most 1 MiB");

  WriteRigYaml(dir / "rig.yaml", ExampleRig());
  for (const char* other : {"rig.xml", "rig.json"}) {
    cv::FileStorage in(dir / "rig.yaml", cv::FileStorage::READ);
    cv::FileStorage out(dir / other, cv::FileStorage::WRITE);
    for (const cv::FileNode& node : in.root()) {
      if (node.isMap()) {
        cv::Mat m;
        node >> m;
        out << node.name() << m;
      } else if (node.isSeq()) {
        std::vector<int> v;
        node >> v;
        out << node.name() << v;
      } else if (node.isInt()) {
        out << node.name() << static_cast<int>(node);
      } else if (node.isString()) {
        out << node.name() << static_cast<std::string>(node);
      } else {
        out << node.name() << static_cast<double>(node);
      }
    }
    out.release();
    const StereoRig read = ReadRigYaml(dir / other);
    EXPECT_EQ(read.image_size, ExampleRig().image_size) << other;
    EXPECT_NEAR(read.right_from_left_translation_mm[0], -60.0, 1e-9) << other;
  }
}

}  // namespace
}  // namespace stereocell::io
