// Image files (PNG, JPEG, BMP, PPM/PGM, TIFF, ...) through OpenCV, with the
// checks OpenCV leaves to the caller: a missing, empty or undecodable file
// is an error naming the path, never an empty cv::Mat.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace stereocell::io {

enum class ImageMode {
  kUnchanged,  // as stored (8-bit gray or BGR, 16-bit kept)
  kGray,       // 8-bit, one channel
  kColor,      // 8-bit BGR
};

// Reads an image; throws IoError / InvalidInput naming the file.
cv::Mat ReadImage(const std::string& path, ImageMode mode = ImageMode::kColor);

// Writes an image atomically; the format follows the extension.
void WriteImage(const std::string& path, const cv::Mat& image);

}  // namespace stereocell::io
