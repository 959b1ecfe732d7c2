#include "stereocell/io/rig_yaml.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"

#include <opencv2/core/persistence.hpp>

#include <cstdint>
#include <filesystem>

namespace stereocell::io {
namespace {

// The matrix stored under `key`, as finite CV_64F values.
cv::Mat ReadAnyMatrix(const cv::FileStorage& fs,
                      const std::string& path,
                      const std::string& key) {
  const cv::FileNode node = fs[key];
  if (node.empty() || node.isNone()) {
    throw InvalidInput::InFile(path, "missing key '" + key + "'");
  }
  // The rig's matrices are small: a header claiming more would make
  // OpenCV allocate what it claims before it reads the data (a fuzzed rig
  // of 17 GB, found by fuzz_rig_yaml).
  const cv::FileNode rows = node["rows"], cols = node["cols"],
                     data = node["data"];
  constexpr int kMaxSide = 16;
  if (!node.isMap() || !rows.isInt() || !cols.isInt() || !data.isSeq() ||
      static_cast<int>(rows) < 1 || static_cast<int>(cols) < 1 ||
      static_cast<int>(rows) > kMaxSide || static_cast<int>(cols) > kMaxSide ||
      data.size() != static_cast<std::size_t>(static_cast<int>(rows)) *
                         static_cast<std::size_t>(static_cast<int>(cols))) {
    throw InvalidInput::InFile(
        path,
        "key '" + key + "' is not a matrix (rows, cols up to " +
            std::to_string(kMaxSide) + " and their rows x cols data)");
  }
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception&) {
    m.release();
  }
  if (m.empty()) {
    throw InvalidInput::InFile(path, "key '" + key + "' is not a matrix");
  }
  m = m.reshape(1);
  m.convertTo(m, CV_64F);
  if (!cv::checkRange(m)) {
    throw InvalidInput::InFile(path,
                               "key '" + key + "' has non-finite entries");
  }
  return m;
}

cv::Mat ReadMatrix(const cv::FileStorage& fs,
                   const std::string& path,
                   const std::string& key,
                   int rows,
                   int cols) {
  cv::Mat m = ReadAnyMatrix(fs, path, key);
  // A vector may be stored as a row or a column.
  const bool vector_ok = (rows == 1 || cols == 1) &&
                         m.total() == static_cast<std::size_t>(rows) *
                                          static_cast<std::size_t>(cols);
  if (vector_ok) m = m.reshape(1, rows).clone();
  if (m.rows != rows || m.cols != cols) {
    throw InvalidInput::InFile(
        path,
        "key '" + key + "' is " + std::to_string(m.rows) + "x" +
            std::to_string(m.cols) + ", expected " + std::to_string(rows) +
            "x" + std::to_string(cols));
  }
  return m;
}

cv::Mat ReadDistortion(const cv::FileStorage& fs,
                       const std::string& path,
                       const std::string& key) {
  const cv::Mat m = ReadAnyMatrix(fs, path, key);
  if (m.rows != 1 && m.cols != 1) {
    throw InvalidInput::InFile(path,
                               "key '" + key +
                                   "' is not a vector of distortion "
                                   "coefficients");
  }
  return m.reshape(1, 1).clone();
}

int ReadInt(const cv::FileStorage& fs,
            const std::string& path,
            const std::string& key) {
  const cv::FileNode node = fs[key];
  if (node.empty() || !node.isInt()) {
    throw InvalidInput::InFile(path,
                               "missing or non-integer key '" + key + "'");
  }
  return static_cast<int>(node);
}

// An optional [x, y, w, h] rectangle that must lie inside the image.
cv::Rect ReadRoi(const cv::FileStorage& fs,
                 const std::string& path,
                 const std::string& key,
                 cv::Size image_size) {
  const cv::FileNode node = fs[key];
  if (node.empty()) return {0, 0, image_size.width, image_size.height};
  bool ok = node.isSeq() && node.size() == 4;
  for (int i = 0; ok && i < 4; ++i) ok = node[i].isInt();
  if (!ok) {
    throw InvalidInput::InFile(path,
                               "key '" + key +
                                   "' must be [x, y, width, height] "
                                   "integers");
  }
  const cv::Rect roi(static_cast<int>(node[0]),
                     static_cast<int>(node[1]),
                     static_cast<int>(node[2]),
                     static_cast<int>(node[3]));
  if (roi.width < 0 || roi.height < 0 ||
      (roi & cv::Rect({0, 0}, image_size)) != roi) {
    throw InvalidInput::InFile(path,
                               "key '" + key + "' lies outside the image");
  }
  return roi;
}

}  // namespace

StereoRig ReadRigYaml(const std::string& path) {
  // A rig file is a few KB. OpenCV's parser recurses on nesting and
  // crashes at about 50 000 levels, so the text is checked first; the size
  // limit also bounds nesting by indentation (quadratic in bytes; 2900
  // levels in 4 MB parse without harm).
  constexpr std::uintmax_t kMaxRigBytes = 1 << 20;
  RequireReadableFile(path);
  const std::uintmax_t bytes = std::filesystem::file_size(path);
  if (bytes > kMaxRigBytes) {
    throw InvalidInput::InFile(
        path,
        "is " + std::to_string(bytes) + " bytes; a rig file is at most 1 MiB");
  }
  // The text is read here only for the check: FileStorage opens the file
  // by its path again, which picks YAML or XML by the extension when the
  // header is absent and puts line numbers in its parse errors (reading
  // from memory does neither).
  RequireShallow(ReadFile(path), path);
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_AUTO);
  } catch (const cv::Exception& e) {
    // For parse errors OpenCV puts "<file>(<line>)" in e.func.
    std::string where;
    const auto open = e.func.rfind('(');
    if (open != std::string::npos && e.func.back() == ')') {
      const std::string line =
          e.func.substr(open + 1, e.func.size() - open - 2);
      if (!line.empty() &&
          line.find_first_not_of("0123456789") == std::string::npos) {
        where = " at line " + line;
      }
    }
    throw InvalidInput::InFile(
        path, "not a valid rig file (parse error" + where + ": " + e.err + ")");
  } catch (const std::exception& e) {
    // OpenCV's parser also lets standard exceptions out (a length_error on
    // a malformed string, found by fuzz_rig_yaml).
    throw InvalidInput::InFile(
        path,
        std::string("not a valid rig file (cannot parse: ") + e.what() + ")");
  }
  if (!fs.isOpened()) {
    throw InvalidInput::InFile(path, "not a valid rig file (cannot parse)");
  }
  StereoRig rig;
  try {
    const cv::FileNode version = fs["version"];
    if (!version.empty() && version.isInt() &&
        static_cast<int>(version) > kRigFileVersion) {
      throw InvalidInput::InFile(path,
                                 "rig file version " +
                                     std::to_string(int(version)) +
                                     " is newer than this build reads (" +
                                     std::to_string(kRigFileVersion) + ")");
    }
    rig.image_size.width = ReadInt(fs, path, "image_width");
    rig.image_size.height = ReadInt(fs, path, "image_height");
    rig.left.camera_matrix = cv::Matx33d(ReadMatrix(fs, path, "M1", 3, 3));
    rig.left.distortion = ReadDistortion(fs, path, "D1");
    rig.right.camera_matrix = cv::Matx33d(ReadMatrix(fs, path, "M2", 3, 3));
    rig.right.distortion = ReadDistortion(fs, path, "D2");
    rig.right_from_left_rotation = cv::Matx33d(ReadMatrix(fs, path, "R", 3, 3));
    const cv::Mat t = ReadMatrix(fs, path, "T", 3, 1);
    rig.right_from_left_translation_mm =
        cv::Vec3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
    const bool has_any =
        !fs["R1"].empty() || !fs["P1"].empty() || !fs["Q"].empty();
    if (has_any) {
      Rectification& r = rig.rectification;
      r.rect_left_from_left = cv::Matx33d(ReadMatrix(fs, path, "R1", 3, 3));
      r.rect_right_from_right = cv::Matx33d(ReadMatrix(fs, path, "R2", 3, 3));
      r.projection_left = cv::Matx34d(ReadMatrix(fs, path, "P1", 3, 4));
      r.projection_right = cv::Matx34d(ReadMatrix(fs, path, "P2", 3, 4));
      r.disparity_to_depth = cv::Matx44d(ReadMatrix(fs, path, "Q", 4, 4));
      r.valid_roi_left = ReadRoi(fs, path, "roi1", rig.image_size);
      r.valid_roi_right = ReadRoi(fs, path, "roi2", rig.image_size);
      rig.has_rectification = true;
    }
    const cv::FileNode units = fs["units"];
    if (!units.empty() && (!units.isString() || std::string(units) != "mm")) {
      throw InvalidInput::InFile(path, "units must be \"mm\"");
    }
    const cv::FileNode source = fs["source"];
    if (!source.empty() && source.isString()) rig.source = std::string(source);
  } catch (const cv::Exception& e) {
    throw InvalidInput::InFile(path, "not a valid rig file: " + e.err);
  } catch (const InvalidInput&) {
    throw;
  } catch (const std::exception& e) {
    throw InvalidInput::InFile(
        path, std::string("not a valid rig file: ") + e.what());
  }
  std::string error;
  if (!rig.Check(&error)) throw InvalidInput::InFile(path, error);
  return rig;
}

void WriteRigYaml(const std::string& path, const StereoRig& rig) {
  std::string error;
  STEREOCELL_CHECK(rig.Check(&error)) << error;
  WriteAtomically(path, [&](const std::string& temp) {
    cv::FileStorage fs(temp,
                       cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) throw IoError::CannotWrite(path, "cannot open");
    fs << "version" << kRigFileVersion;
    fs << "units"
       << "mm";
    fs << "source" << rig.source;
    fs << "image_width" << rig.image_size.width;
    fs << "image_height" << rig.image_size.height;
    fs << "M1" << cv::Mat(rig.left.camera_matrix);
    fs << "D1" << rig.left.distortion;
    fs << "M2" << cv::Mat(rig.right.camera_matrix);
    fs << "D2" << rig.right.distortion;
    fs << "R" << cv::Mat(rig.right_from_left_rotation);
    fs << "T" << cv::Mat(rig.right_from_left_translation_mm);
    if (rig.has_rectification) {
      const Rectification& r = rig.rectification;
      fs << "R1" << cv::Mat(r.rect_left_from_left);
      fs << "R2" << cv::Mat(r.rect_right_from_right);
      fs << "P1" << cv::Mat(r.projection_left);
      fs << "P2" << cv::Mat(r.projection_right);
      fs << "Q" << cv::Mat(r.disparity_to_depth);
      for (const auto& [key, roi] : {std::pair{"roi1", r.valid_roi_left},
                                     std::pair{"roi2", r.valid_roi_right}}) {
        fs << key << "[" << roi.x << roi.y << roi.width << roi.height << "]";
      }
    }
    fs.release();
  });
}

}  // namespace stereocell::io
