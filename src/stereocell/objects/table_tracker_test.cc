// The table plane over a sequence: kept while the table stays, fitted
// afresh when it moved, on rendered stages with their true planes.
#include "stereocell/objects/table_tracker.h"

#include "stereocell/rectify/rectification.h"
#include "stereocell/synth/render.h"
#include "stereocell/synth/stage.h"

#include <gtest/gtest.h>

#include <cmath>

namespace stereocell::objects {
namespace {

struct RenderedPair {
  cv::Mat left, right;  // rectified
};

RenderedPair Render(const synth::Scene& scene,
                    const synth::SynthRig& rig,
                    const StereoRig& rectified,
                    unsigned noise_seed) {
  const synth::StereoViews views =
      synth::RenderStereo(scene, rig, {}, noise_seed);
  const auto rect = rectify::RectifyPair(rectify::BuildRectifyMaps(rectified),
                                         views.left.image,
                                         views.right.image);
  return {rect.left, rect.right};
}

TEST(TableTracker, KeepsThePlaneUntilTheTableMovesThenFitsAfresh) {
  synth::SynthRigOptions rig_options;
  rig_options.image_size = {640, 480};
  rig_options.focal_px = 525;
  const synth::SynthRig rig = synth::RandomRig(rig_options, 7);
  const StereoRig rectified = rectify::WithRectification({}, rig.rig);
  synth::StageOptions stage_options;
  stage_options.objects = 4;
  const synth::Scene scene = synth::RandomStage(stage_options, rig, 7);
  // The same stage twice (each frame its own sensor noise), then with the
  // table 15 mm farther from the cameras (a rig raised on its stand).
  synth::SynthRig raised = rig;
  raised.table_from_left_translation_mm[2] += 15;
  const RenderedPair a = Render(scene, rig, rectified, 1);
  const RenderedPair b = Render(scene, rig, rectified, 2);
  const RenderedPair c = Render(scene, raised, rectified, 3);
  TableTracker tracker;
  const TablePlaneOptions fit;
  const TablePlane first = tracker.Update(a.left, a.right, rectified, fit, "a");
  EXPECT_EQ(tracker.how(), "fitted");
  const double stage = rig.table_from_left_translation_mm[2];
  EXPECT_NEAR(first.distance_mm, stage, 2.0);
  const TablePlane second =
      tracker.Update(b.left, b.right, rectified, fit, "b");
  EXPECT_EQ(tracker.how(), "kept");
  EXPECT_LT(tracker.moved_mm(), 1.0);
  EXPECT_EQ(second.distance_mm, first.distance_mm);
  const TablePlane third = tracker.Update(c.left, c.right, rectified, fit, "c");
  EXPECT_EQ(tracker.how(), "refit");
  EXPECT_GT(tracker.moved_mm(), TableTrackOptions{}.moved_mm);
  EXPECT_NEAR(third.distance_mm - first.distance_mm, 15.0, 1.0);
  // And that plane is kept from there on; Reset fits again.
  tracker.Update(c.left, c.right, rectified, fit, "c");
  EXPECT_EQ(tracker.how(), "kept");
  tracker.Reset();
  tracker.Update(c.left, c.right, rectified, fit, "c");
  EXPECT_EQ(tracker.how(), "fitted");
}

TEST(TableTracker, OptionsAreChecked) {
  TableTrackOptions o;
  o.moved_mm = 0;
  std::string why;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("moved_mm"), std::string::npos);
  o = {};
  o.check_width_px = 10;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("check_width_px"), std::string::npos);
}

}  // namespace
}  // namespace stereocell::objects
