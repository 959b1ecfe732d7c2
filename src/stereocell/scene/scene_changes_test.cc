// What changed between two frames, against scenes built by hand.
#include "stereocell/scene/scene_changes.h"

#include <gtest/gtest.h>

#include <map>

namespace stereocell::scene {
namespace {

SceneObject Object(const std::string& cls, double x, double y, double h) {
  SceneObject o;
  o.cls = cls;
  o.centre_mm = {x, y};
  o.height_mm = h;
  return o;
}

std::map<std::string, int> Kinds(const SceneChanges& c) {
  std::map<std::string, int> n;
  for (const auto& change : c.changes) ++n[change.kind];
  return n;
}

TEST(SceneChanges, AddedMovedRemovedAndUnchanged) {
  StageScene before, after;
  before.objects = {Object("square", 0, 0, 40),
                    Object("circle", 200, 0, 80),
                    Object("triangle", 0, 200, 30)};
  // The square nudged by 3 mm (noise), the circle moved 60 mm, the
  // triangle taken away, a rectangle put down.
  after.objects = {Object("circle", 260, 0, 80.5),
                   Object("square", 3, 0, 41),
                   Object("rectangle", -150, -150, 20)};
  const SceneChanges c = CompareScenes(before, after);
  EXPECT_EQ(c.unchanged, 1);
  EXPECT_EQ(
      Kinds(c),
      (std::map<std::string, int>{{"added", 1}, {"moved", 1}, {"removed", 1}}));
  ASSERT_EQ(c.previous_of.size(), 3u);
  EXPECT_EQ(c.previous_of[0], 1);
  EXPECT_EQ(c.previous_of[1], 0);
  EXPECT_EQ(c.previous_of[2], -1);
  // Moved first, with where from and to.
  ASSERT_EQ(c.changes.size(), 3u);
  EXPECT_EQ(c.changes[0].kind, "moved");
  EXPECT_EQ(c.changes[0].from_mm, cv::Point2d(200, 0));
  EXPECT_EQ(c.changes[0].to_mm, cv::Point2d(260, 0));
  const nlohmann::json j = SceneChangesJson(c);
  ASSERT_EQ(j.size(), 3u);
  EXPECT_FALSE(j[1].contains("from_mm"));  // added
  EXPECT_FALSE(j[2].contains("to_mm"));    // removed
  EXPECT_EQ(j[2]["class"], "triangle");
  // The same scene: nothing changed.
  const SceneChanges same = CompareScenes(after, after);
  EXPECT_TRUE(same.changes.empty());
  EXPECT_EQ(same.unchanged, 3);
}

TEST(SceneChanges, NearestPairsFirstAndClassesKeptApart) {
  // Two squares swapped for two nearer ones: each paired with its nearest
  // (not in order); a circle put down 200 mm from them pairs with none.
  StageScene before, after;
  before.objects = {Object("square", 0, 0, 40), Object("square", 100, 0, 40)};
  after.objects = {Object("square", 102, 0, 40),
                   Object("square", 1, 0, 40),
                   Object("circle", 300, 0, 50)};
  SceneChanges c = CompareScenes(before, after);
  EXPECT_EQ(c.previous_of, (std::vector<int>{1, 0, -1}));
  EXPECT_EQ(Kinds(c), (std::map<std::string, int>{{"added", 1}}));
  // Beyond max_pair_mm: removed there, added here; and a circle does not
  // pair with a square 100 mm away.
  before.objects = {Object("circle", -100, 0, 50)};
  c = CompareScenes(before, after);
  EXPECT_EQ(Kinds(c),
            (std::map<std::string, int>{{"added", 3}, {"removed", 1}}));
  // A class that wavers in place (noise on a top's outline) is no change.
  before.objects = {Object("square", 0, 0, 40)};
  after.objects = {Object("rectangle", 2, 1, 41)};
  EXPECT_TRUE(CompareScenes(before, after).changes.empty());
  // A height change (turned over, stacked) is a move too.
  before.objects = {Object("square", 0, 0, 40)};
  after.objects = {Object("square", 0, 0, 80)};
  EXPECT_EQ(Kinds(CompareScenes(before, after)),
            (std::map<std::string, int>{{"moved", 1}}));
}

TEST(SceneChanges, TheCameraFrameWinsOverAMovedTableFrame) {
  // A plane fitted afresh shifts every table-frame centre by 12 mm; the
  // tops did not move in the camera frame: nothing changed.
  StageScene before, after;
  before.objects = {Object("square", 0, 0, 40)};
  after.objects = {Object("square", 12, 0, 40)};
  before.objects[0].top_camera_mm = cv::Point3d(10, 20, 600);
  after.objects[0].top_camera_mm = cv::Point3d(10.5, 20, 600.5);
  EXPECT_TRUE(CompareScenes(before, after).changes.empty());
  // Without them, the table frame says it moved.
  after.objects[0].top_camera_mm.reset();
  EXPECT_EQ(CompareScenes(before, after).changes.size(), 1u);
}

TEST(SceneChanges, OptionsAreChecked) {
  ChangeOptions o;
  o.moved_mm = o.max_pair_mm;
  std::string why;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("moved_mm"), std::string::npos);
  EXPECT_THROW(CompareScenes({}, {}, o), std::exception);
}

}  // namespace
}  // namespace stereocell::scene
