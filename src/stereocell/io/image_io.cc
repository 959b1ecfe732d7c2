#include "stereocell/io/image_io.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"

#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <vector>

namespace stereocell::io {

cv::Mat ReadImage(const std::string& path, ImageMode mode) {
  const std::string bytes = ReadFile(path);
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
