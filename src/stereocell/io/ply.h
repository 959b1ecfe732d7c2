// PLY point clouds for MeshLab and Open3D: binary little-endian, float x y
// z and uchar red green blue per vertex.
#pragma once

#include <opencv2/core.hpp>

#include <string>

namespace stereocell::io {

// Writes the finite points of `points` (CV_32FC3) with their colours
// (CV_8UC3 BGR, same size) atomically; returns the number written.
int WritePlyPoints(const std::string& path,
                   const cv::Mat& points,
                   const cv::Mat& colours_bgr);

}  // namespace stereocell::io
