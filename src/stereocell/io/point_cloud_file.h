// Point cloud files for MeshLab, Open3D, PCL and three.js:
// - PLY, binary little-endian (default) or ASCII: float x y z, uchar red
//   green blue per vertex;
// - .xyz text, MeshLab's: one "x y z r g b" line per point;
// - PCD (PCL), binary or ASCII: FIELDS x y z rgb, rgb packed in a float.
// Readers take what these writers write and the common variants (double
// or float coordinates, any other vertex properties, PCD rgb as float or
// uint, ASCII or binary), name the file and the fault otherwise, and never
// allocate more than the file can hold.
#pragma once

#include "stereocell/core/point_set.h"

#include <string>

namespace stereocell::io {

enum class CloudFormat { kPlyBinary, kPlyAscii, kXyz, kPcdBinary, kPcdAscii };

// The format for a file name: .ply, .xyz, .pcd (ASCII variants when
// `ascii`); throws InvalidConfiguration for another extension.
CloudFormat CloudFormatFor(const std::string& path, bool ascii);

// Writes `cloud` to `path` (callers wanting atomic output pass a temporary
// path from OutputSet); points with a non-finite coordinate are skipped.
// Returns the number of points written.
std::size_t WritePointSet(const std::string& path,
                          const PointSet& cloud,
                          CloudFormat format);

// Reads a cloud by its extension; points with a non-finite coordinate are
// dropped and counted in *dropped (if given). Throws InvalidInput naming
// the file for malformed, truncated or unsupported content.
PointSet ReadPointSet(const std::string& path, std::size_t* dropped = nullptr);

}  // namespace stereocell::io
