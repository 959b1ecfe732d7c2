#include "stereocell/scene/stage_model.h"

#include "stereocell/core/error.h"
#include "stereocell/io/mesh_file.h"

#include <gtest/gtest.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/io/TriangleMeshIO.h>

#include "tests/testing/testing.h"
#include <cmath>
#include <fstream>

namespace stereocell::scene {
namespace {

// A rotated box given by its top corners, a cylinder and a triangular
// prism on the table.
StageScene ThreeObjects() {
  StageScene s;
  SceneObject box;
  box.cls = "rectangle";
  box.centre_mm = {100, 50};
  box.height_mm = 40;
  box.size_mm = {80, 50};
  const double a = 30 * CV_PI / 180;
  for (const auto& [u, v] :
       {std::pair{40.0, 25.0}, {-40.0, 25.0}, {-40.0, -25.0}, {40.0, -25.0}}) {
    box.corners_mm.emplace_back(100 + u * std::cos(a) - v * std::sin(a),
                                50 + u * std::sin(a) + v * std::cos(a));
  }
  SceneObject cylinder;
  cylinder.cls = "circle";
  cylinder.centre_mm = {-120, -30};
  cylinder.height_mm = 75.5;
  cylinder.size_mm = {60};
  SceneObject prism;
  prism.cls = "triangle";
  prism.centre_mm = {0, 120};
  prism.height_mm = 20;
  prism.size_mm = {70};
  prism.corners_mm = {{-35, 100}, {35, 100}, {0, 100 + 35 * std::sqrt(3.0)}};
  s.objects = {box, cylinder, prism};
  return s;
}

// Open3D reads our stage mesh as a closed, oriented surface whose volume
// is the slab's plus each solid's, and whose top is the tallest object.
TEST(StageModel, MeshIsWatertightWithTheSolidsVolumes) {
  const StageScene s = ThreeObjects();
  const TriangleMesh mesh = StageMesh(s, 60);
  testing::TempDir dir;
  io::WriteMeshPly(dir / "stage.ply", mesh);
  open3d::geometry::TriangleMesh o;
  ASSERT_TRUE(open3d::io::ReadTriangleMesh(dir / "stage.ply", o));
  EXPECT_EQ(o.vertices_.size(), mesh.vertices.size());
  EXPECT_EQ(o.triangles_.size(), mesh.faces.size());
  EXPECT_TRUE(o.IsWatertight());
  EXPECT_TRUE(o.IsOrientable());
  EXPECT_NEAR(o.GetMaxBound().z(), 75.5, 1e-4);
  EXPECT_NEAR(o.GetMinBound().z(), -10, 1e-4);
  // Volumes: slab (extent + margin, 10 mm) + box + 48-gon + triangle.
  const Eigen::Vector3d lo = o.GetMinBound(), hi = o.GetMaxBound();
  const double slab = (hi.x() - lo.x()) * (hi.y() - lo.y()) * 9.9;
  const double polygon = 48 / 2.0 * 30 * 30 * std::sin(2 * CV_PI / 48);
  const double expected =
      slab + 80 * 50 * 40 + polygon * 75.5 + std::sqrt(3.0) / 4 * 70 * 70 * 20;
  EXPECT_NEAR(o.GetVolume(), expected, 1e-4 * expected);
}

TEST(StageModel, PickListThroughARobotTransform) {
  const StageScene s = ThreeObjects();
  // Robot base: rotated 90 degrees about z and 500 mm away.
  const cv::Matx44d robot(0, -1, 0, 500, 1, 0, 0, 20, 0, 0, 1, -5, 0, 0, 0, 1);
  const nlohmann::json picks = PickList(s, robot, 10);
  ASSERT_EQ(picks.size(), 3u);
  const auto& box = picks[0];
  // Top centre (100, 50, 40) -> (500 - 50, 20 + 100, 40 - 5).
  EXPECT_NEAR(box["top_centre_mm"][0].get<double>(), 450, 1e-9);
  EXPECT_NEAR(box["top_centre_mm"][1].get<double>(), 120, 1e-9);
  EXPECT_NEAR(box["top_centre_mm"][2].get<double>(), 35, 1e-9);
  EXPECT_NEAR(box["approach"][2].get<double>(), -1, 1e-12);
  EXPECT_NEAR(box["width_mm"].get<double>(), 50, 1e-3);
  EXPECT_NEAR(box["opening_mm"].get<double>(), 70, 1e-3);
  EXPECT_NEAR(picks[1]["width_mm"].get<double>(), 60, 0.5);
  // A triangle of side 70 is 60.6 mm across its narrowest.
  EXPECT_NEAR(picks[2]["width_mm"].get<double>(), 35 * std::sqrt(3.0), 0.1);
}

TEST(StageModel, SurfacePointsLieOnTheSolids) {
  const StageScene s = ThreeObjects();
  const PointSet p = StagePoints(s, 2);
  ASSERT_GT(p.size(), 10000u);
  int on_box_top = 0;
  for (const auto& q : p.points) {
    EXPECT_GE(q.z, 0.0f);
    EXPECT_LE(q.z, 75.5f);
    on_box_top +=
        std::abs(q.z - 40) < 1e-3 && std::hypot(q.x - 100, q.y - 50) < 20;
  }
  EXPECT_GT(on_box_top, 100);  // the box's top, at its height
}

TEST(StageModel, RigidTransformFilesAreChecked) {
  testing::TempDir dir;
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  const cv::Matx44d m = ReadRigidTransform(
      write("ok.json", "[[1,0,0,10],[0,1,0,20],[0,0,1,30],[0,0,0,1]]"));
  EXPECT_EQ(m(1, 3), 20);
  for (const auto& [name, text] :
       {std::pair{"short.txt", "1 0 0 0 1 0"},
        std::pair{"row.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 1 1"},
        std::pair{"scale.txt", "2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"},
        std::pair{"word.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 one"}}) {
    try {
      ReadRigidTransform(write(name, text));
      ADD_FAILURE() << name << " accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace stereocell::scene
