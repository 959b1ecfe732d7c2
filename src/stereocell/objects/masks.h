// Binary masks (CV_8U, 255 set) as the objects stage uses them: holes
// filled, and the components that touch a seed.
#pragma once

#include <opencv2/core.hpp>

namespace stereocell::objects {

// `mask` with its holes filled: every outer contour drawn filled.
cv::Mat FillHoles(const cv::Mat& mask);

// The components of `grow | seed` (`connectivity` 8 or 4) that hold a
// pixel of `seed`.
cv::Mat Touching(const cv::Mat& grow,
                 const cv::Mat& seed,
                 int connectivity = 8);

}  // namespace stereocell::objects
