#include "stereocell/io/image_io.h"

#include "stereocell/core/error.h"
#include "stereocell/core/stereo_rig.h"
#include "stereocell/io/file_util.h"

#include <opencv2/imgcodecs.hpp>

#include <cstdint>
#include <filesystem>
#include <vector>

namespace stereocell::io {

namespace {

// Catches the common damage before the decoder sees it (and prints its own
// warnings on stderr): a PNG or JPEG cut short, or a PNG whose header
// claims a size that would be allocated before anything is decoded.
void CheckEncoded(const std::string& path, const std::string& bytes) {
  const auto u = [&](std::size_t i) {
    return static_cast<unsigned char>(bytes[i]);
  };
  if (bytes.size() >= 24 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) {
    const uint32_t w = (u(16) << 24) | (u(17) << 16) | (u(18) << 8) | u(19);
    const uint32_t h = (u(20) << 24) | (u(21) << 16) | (u(22) << 8) | u(23);
    if (w > static_cast<uint32_t>(kMaxImageSide) ||
        h > static_cast<uint32_t>(kMaxImageSide)) {
      throw InvalidInput::InFile(path,
                                 "PNG claims " + std::to_string(w) + "x" +
                                     std::to_string(h) +
                                     " pixels, above the limit of " +
                                     std::to_string(kMaxImageSide) + " a side");
    }
    if (bytes.size() < 12 || bytes.compare(bytes.size() - 8, 4, "IEND") != 0) {
      throw InvalidInput::InFile(path,
                                 "truncated PNG (no IEND chunk at the "
                                 "end)");
    }
  } else if (bytes.size() >= 3 && u(0) == 0xFF && u(1) == 0xD8 &&
             u(2) == 0xFF) {
    // JPEG: the end-of-image marker, allowing trailing padding.
    std::size_t end = bytes.size();
    while (end > 2 && u(end - 1) == 0) --end;
    if (end < 4 || u(end - 2) != 0xFF || u(end - 1) != 0xD9) {
      throw InvalidInput::InFile(path,
                                 "truncated JPEG (no end-of-image "
                                 "marker)");
    }
  }
}

}  // namespace

cv::Mat ReadImage(const std::string& path, ImageMode mode) {
  const std::string bytes = ReadFile(path);
  CheckEncoded(path, bytes);
  int flags = cv::IMREAD_COLOR;
  if (mode == ImageMode::kGray) flags = cv::IMREAD_GRAYSCALE;
  if (mode == ImageMode::kUnchanged) flags = cv::IMREAD_UNCHANGED;
  cv::Mat image;
  try {
    const cv::Mat buffer(1,
                         static_cast<int>(bytes.size()),
                         CV_8U,
                         const_cast<char*>(bytes.data()));
    image = cv::imdecode(buffer, flags);
  } catch (const cv::Exception& e) {
    throw InvalidInput::InFile(path, "cannot decode image: " + e.msg);
  }
  if (image.empty()) {
    throw InvalidInput::InFile(
        path,
        "not a readable image (truncated, corrupt, or not an image "
        "format OpenCV reads)");
  }
  if (image.cols < kMinImageSide || image.rows < kMinImageSide ||
      image.cols > kMaxImageSide || image.rows > kMaxImageSide) {
    throw InvalidInput::InFile(
        path,
        "image is " + std::to_string(image.cols) + "x" +
            std::to_string(image.rows) + "; stereocell takes " +
            std::to_string(kMinImageSide) + " to " +
            std::to_string(kMaxImageSide) + " pixels a side");
  }
  return image;
}

void WriteImage(const std::string& path, const cv::Mat& image) {
  STEREOCELL_CHECK(!image.empty()) << "writing an empty image to " << path;
  std::string ext = std::filesystem::path(path).extension().string();
  if (ext.empty()) {
    throw InvalidInput::InFile(path,
                               "no extension: cannot pick an image "
                               "format (use .png)");
  }
  std::vector<uchar> encoded;
  bool ok = false;
  try {
    ok = cv::imencode(ext, image, encoded);
  } catch (const cv::Exception& e) {
    throw IoError::CannotWrite(path, e.msg);
  }
  if (!ok) throw IoError::CannotWrite(path, "encoding as " + ext + " failed");
  WriteFileAtomically(path, std::string(encoded.begin(), encoded.end()));
}

}  // namespace stereocell::io
