// PFM (portable float map), Middlebury's format for disparity and depth.
//
// Header: "Pf" (1 channel) or "PF" (3 channels), then "W H", then a scale
// whose sign gives the byte order (negative = little-endian); rows are
// stored bottom to top. Non-finite values are kept as they are (Middlebury
// uses +inf for unknown; stereocell writes NaN for invalid).
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace stereocell::io {

// Reads a 1-channel PFM into CV_32FC1 (3-channel files are rejected).
// Throws InvalidInput naming the file for a bad header, a size above
// kMaxPfmPixels or a truncated body.
cv::Mat ReadPfm(const std::string& path);

// Writes a CV_32FC1 image as little-endian "Pf", atomically.
void WritePfm(const std::string& path, const cv::Mat& image);

// Largest image ReadPfm accepts (width * height).
inline constexpr long long kMaxPfmPixels = 100'000'000;

}  // namespace stereocell::io
