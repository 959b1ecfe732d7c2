#include "stereocell/io/pfm.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"

#include <cctype>
#include <cstdint>
#include <cstring>
#include <sstream>

namespace stereocell::io {

cv::Mat ReadPfm(const std::string& path) {
  const std::string bytes = ReadFile(path);
  // The header is three whitespace-separated tokens, then one whitespace
  // character, then the raw floats.
  std::size_t pos = 0;
  auto token = [&]() {
    while (pos < bytes.size() &&
           std::isspace(static_cast<unsigned char>(bytes[pos]))) {
      ++pos;
    }
    const std::size_t start = pos;
    while (pos < bytes.size() &&
           !std::isspace(static_cast<unsigned char>(bytes[pos]))) {
      ++pos;
    }
    return bytes.substr(start, pos - start);
  };
  const std::string magic = token();
  if (magic == "PF") {
    throw InvalidInput::InFile(path,
                               "3-channel PFM; expected a 1-channel "
                               "'Pf' map");
  }
  if (magic != "Pf") {
    throw InvalidInput::InFile(path, "not a PFM file (expected 'Pf' header)");
  }
  long long width = 0, height = 0;
  double scale = 0;
  try {
    width = std::stoll(token());
    height = std::stoll(token());
    scale = std::stod(token());
  } catch (const std::exception&) {
    throw InvalidInput::InFile(path, "malformed PFM header");
  }
  if (width <= 0 || height <= 0 || scale == 0) {
    throw InvalidInput::InFile(path, "malformed PFM header (size or scale)");
  }
  if (width > kMaxPfmPixels || height > kMaxPfmPixels ||
      width * height > kMaxPfmPixels) {
    throw InvalidInput::InFile(path,
                               "PFM of " + std::to_string(width) + "x" +
                                   std::to_string(height) +
                                   " exceeds the limit of " +
                                   std::to_string(kMaxPfmPixels) + " pixels");
  }
  ++pos;  // the single whitespace after the scale
  const std::size_t needed =
      static_cast<std::size_t>(width * height) * sizeof(float);
  if (pos > bytes.size() || bytes.size() - pos < needed) {
    throw InvalidInput::InFile(
        path,
        "truncated PFM: expected " + std::to_string(needed) + " bytes of data");
  }
  const bool little = scale < 0;
  cv::Mat image(static_cast<int>(height), static_cast<int>(width), CV_32F);
  const char* data = bytes.data() + pos;
  for (int r = 0; r < image.rows; ++r) {
    // Rows are stored bottom to top.
    float* row = image.ptr<float>(image.rows - 1 - r);
    std::memcpy(row,
                data + static_cast<std::size_t>(r) * width * 4,
                static_cast<std::size_t>(width) * 4);
    if (!little) {
      for (int c = 0; c < image.cols; ++c) {
        uint32_t v;
        std::memcpy(&v, &row[c], 4);
        v = __builtin_bswap32(v);
        std::memcpy(&row[c], &v, 4);
      }
    }
  }
  return image;
}

void WritePfm(const std::string& path, const cv::Mat& image) {
  STEREOCELL_CHECK(image.type() == CV_32FC1)
      << "WritePfm needs CV_32FC1, got type " << image.type();
  std::ostringstream s;
  s << "Pf\n" << image.cols << " " << image.rows << "\n-1\n";
  std::string bytes = s.str();
  const std::size_t header = bytes.size();
  const std::size_t row_bytes = static_cast<std::size_t>(image.cols) * 4;
  bytes.resize(header + row_bytes * static_cast<std::size_t>(image.rows));
  for (int r = 0; r < image.rows; ++r) {
    std::memcpy(&bytes[header + static_cast<std::size_t>(r) * row_bytes],
                image.ptr<float>(image.rows - 1 - r),
                row_bytes);
  }
  WriteFileAtomically(path, bytes);
}

}  // namespace stereocell::io
