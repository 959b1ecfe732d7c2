// Triangle meshes as PLY or OBJ. PLY: (binary little-endian: float x y z, uchar
// red green blue per vertex; a list of int vertex indices per face), which
// MeshLab and Open3D open.
#pragma once

#include "stereocell/core/triangle_mesh.h"

#include <string>

namespace stereocell::io {

// Writes `mesh` to `path` (throws IoError naming it).
void WriteMeshPly(const std::string& path, const TriangleMesh& mesh);

// Wavefront OBJ with vertex colours ("v x y z r g b", r g b in 0..1, which
// MeshLab and Open3D read); faces 1-based.
void WriteMeshObj(const std::string& path, const TriangleMesh& mesh);

}  // namespace stereocell::io
