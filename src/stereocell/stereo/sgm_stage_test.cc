// Our SGM on a rendered work stage with exact ground truth.
#include "stereocell/eval/disparity_metrics.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/stereo/sgm.h"
#include "stereocell/synth/render.h"
#include "stereocell/synth/stage.h"

#include <gtest/gtest.h>

namespace stereocell::stereo {
namespace {

TEST(SgmStage, RenderedStageBad2AtMostTwoPercent) {
  synth::SynthRigOptions rig_options;
  rig_options.image_size = {640, 480};
  rig_options.focal_px = 525;
  const synth::SynthRig rig = synth::RandomRig(rig_options, 5);
  synth::StageOptions stage_options;
  const synth::Scene scene = synth::RandomStage(stage_options, rig, 5);
  synth::RenderOptions render;
  const synth::StereoViews views =
      synth::RenderStereo(scene, rig, render, /*noise_seed=*/1);
  const auto& left = views.left;
  const auto& right = views.right;
  const StereoRig rectified = rectify::WithRectification({}, rig.rig);
  const auto rect = rectify::RectifyPair(
      rectify::BuildRectifyMaps(rectified), left.image, right.image);
  const auto truth = synth::RenderRectifiedTruth(scene, rectified, rig);
  SgmOptions options;
  const double f = rectified.rectification.f_px();
  const double b = rectified.rectification.baseline_mm();
  options.range.num_disparities =
      16 * static_cast<int>(std::ceil(f * b / 450.0 / 16.0));
  const cv::Mat d = ComputeSgm(options, rect.left, rect.right);
  const cv::Mat roi_mask = [&] {
    cv::Mat m = truth.visibility == 255;
    cv::Mat inside(m.size(), CV_8U, cv::Scalar(0));
    inside(rectified.rectification.valid_roi_left).setTo(255);
    return m & inside;
  }();
  const auto score = eval::ScoreDisparity(d, truth.disparity, roi_mask, 2.0);
  RecordProperty("bad2_pct", std::to_string(score.bad_pct));
  RecordProperty("coverage_pct", std::to_string(score.coverage_pct));
  EXPECT_LE(score.bad_pct, 2.0);
}

}  // namespace
}  // namespace stereocell::stereo
