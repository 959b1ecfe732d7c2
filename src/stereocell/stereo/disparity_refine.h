// Post-processing of a disparity map (CV_32F, NaN invalid) after a matcher:
// hole filling from the background side and a median filter that ignores
// invalid pixels.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace stereocell::stereo {

enum class FillMethod {
  kScanline,        // FillDisparityHoles
  kEightDirections  // FillDisparityHolesEightDirections
};

struct DisparityRefineOptions {
  bool fill_holes = true;
  FillMethod fill_method = FillMethod::kEightDirections;
  // Eight-direction fill only: a ray that runs longer than this without a
  // valid pixel offers nothing, so a hole wider than twice this (a
  // textureless floor, a blank wall) stays NaN instead of being guessed;
  // 0 = no limit; -1 = the number of disparities searched (a matcher
  // resolves it; here it means no limit): occlusion holes are at most that
  // wide.
  int fill_max_ray_px = -1;
  int median_size = 5;  // 0 = off, else 3 or 5 (MedianFilterDisparity)
  int threads = 0;      // for the fill and the median; 0 = all cores

  bool Check(std::string* error) const;
};

// Every invalid (NaN) pixel filled from the background side, along rows:
// each maximal run of NaN in a row takes the smaller (= farther) of the two
// valid disparities at its ends; a run that touches the left or right
// border takes its one valid end. A row with no valid pixel at all is then
// filled per pixel with the smaller of the nearest filled rows above and
// below (the one that exists). A map without any valid pixel stays all NaN.
// Valid pixels are returned unchanged.
cv::Mat FillDisparityHoles(const cv::Mat& disparity);

// Every invalid pixel filled from the background side along 8 rays (in
// the spirit of Hirschmueller 2008): for an invalid pixel, the first valid
// pixel along each of the rays to the left, right, up, down and the four
// diagonals (up to 8 candidates, a ray leaving the image gives none); it
// takes the second smallest candidate (the only one, if just one ray hits),
// which stays on the background side but ignores a single stray low value.
// Pixels that no ray reaches are then filled by FillDisparityHoles. With
// max_ray_px > 0 a ray offers its pixel only within max_ray_px steps, and
// pixels no ray offers anything stay NaN. Valid pixels are returned
// unchanged; a map without any valid pixel stays NaN.
cv::Mat FillDisparityHolesEightDirections(const cv::Mat& disparity,
                                          int max_ray_px = 0,
                                          int threads = 0);

// Median over the valid pixels of the size x size window (size 3 or 5; the
// window is clipped at the image border): a valid pixel takes the median of
// the valid values in its window (the mean of the two middle ones when
// their count is even); an invalid pixel stays NaN, so the filter never
// fills holes. `threads`: 0 = all cores (the result is the same).
cv::Mat MedianFilterDisparity(const cv::Mat& disparity,
                              int size,
                              int threads = 0);

// The fill (if fill_holes, by fill_method), then the median (if
// median_size > 0). Throws InvalidConfiguration unless options.Check().
cv::Mat RefineDisparity(const cv::Mat& disparity,
                        const DisparityRefineOptions& options);

}  // namespace stereocell::stereo
