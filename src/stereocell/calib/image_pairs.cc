#include "stereocell/calib/image_pairs.h"

#include "stereocell/core/error.h"
#include "stereocell/core/parallel.h"
#include "stereocell/core/progress.h"
#include "stereocell/io/file_util.h"
#include "stereocell/io/image_io.h"

namespace stereocell::calib {

std::vector<StereoImagePair> LoadImagePairs(const std::string& left_glob,
                                            const std::string& right_glob,
                                            bool quiet) {
  const std::vector<std::string> left = io::ExpandGlob(left_glob);
  const std::vector<std::string> right = io::ExpandGlob(right_glob);
  if (left.size() != right.size()) {
    throw InvalidInput("'" + left_glob + "' matches " +
                       std::to_string(left.size()) + " files but '" +
                       right_glob + "' matches " +
                       std::to_string(right.size()) +
                       ": left and right images must pair up one to one");
  }
  return LoadImagePairs(left, right, quiet);
}

std::vector<StereoImagePair> LoadImagePairs(
    const std::vector<std::string>& left,
    const std::vector<std::string>& right,
    bool quiet) {
  if (left.size() != right.size()) {
    throw InvalidInput(std::to_string(left.size()) + " left images but " +
                       std::to_string(right.size()) +
                       " right ones: left and right images must pair up one "
                       "to one");
  }
  std::vector<StereoImagePair> pairs(left.size());
  Progress progress("reading images", 2 * left.size(), quiet);
  ParallelFor(2 * left.size(), [&](std::size_t job) {
    const std::size_t i = job / 2;
    if (job % 2 == 0) {
      pairs[i].left_name = left[i];
      pairs[i].left = io::ReadImage(left[i], io::ImageMode::kGray);
    } else {
      pairs[i].right_name = right[i];
      pairs[i].right = io::ReadImage(right[i], io::ImageMode::kGray);
    }
    progress.Step();
  });
  return pairs;
}

}  // namespace stereocell::calib
