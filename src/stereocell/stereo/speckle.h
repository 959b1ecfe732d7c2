// Speckle removal on a fixed-point disparity map, cv::filterSpeckles's
// result on two threads.
#pragma once

#include <opencv2/core.hpp>

namespace stereocell::stereo {

// *disparity: CV_16SC1. The 4-connected regions of pixels other than
// `invalid` whose neighbours differ by at most max_diff and that have at
// most max_size pixels become `invalid`: the map cv::filterSpeckles(
// *disparity, invalid, max_size, max_diff) gives (tests hold them equal).
// With threads != 1 OpenCV's flood fill (one thread) runs on the top and
// bottom halves at once; a region crossing between them that one half
// took for a speckle is put back where the whole region is larger than
// max_size (a search of at most max_size + 1 pixels from the seam).
void FilterSpeckles(cv::Mat* disparity,
                    short invalid,
                    int max_size,
                    int max_diff,
                    int threads = 0);

}  // namespace stereocell::stereo
