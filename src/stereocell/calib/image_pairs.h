// Loading chessboard pairs from two globs.
#pragma once

#include "stereocell/calib/stereo_calibration.h"

#include <string>
#include <vector>

namespace stereocell::calib {

// Expands both globs (sorted), pairs the files in order and reads them as
// 8-bit gray. Throws InvalidInput when a glob matches nothing or the counts
// differ (naming both patterns and counts), IoError / InvalidInput naming
// the file that cannot be read.
std::vector<StereoImagePair> LoadImagePairs(const std::string& left_glob,
                                            const std::string& right_glob,
                                            bool quiet);

// The same for two lists of files, paired in the order given.
std::vector<StereoImagePair> LoadImagePairs(
    const std::vector<std::string>& left,
    const std::vector<std::string>& right,
    bool quiet);

}  // namespace stereocell::calib
