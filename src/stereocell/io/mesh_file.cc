#include "stereocell/io/mesh_file.h"

#include "stereocell/core/error.h"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace stereocell::io {

void WriteMeshPly(const std::string& path, const TriangleMesh& mesh) {
  STEREOCELL_CHECK(mesh.colours.empty() ||
                   mesh.colours.size() == mesh.vertices.size());
  std::ofstream out(path, std::ios::binary);
  if (!out) throw IoError("cannot write '" + path + "'");
  out << "ply\nformat binary_little_endian 1.0\n"
      << "comment stereocell mesh, mm, frame " << mesh.frame << "\n"
      << "element vertex " << mesh.vertices.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      << "element face " << mesh.faces.size() << "\n"
      << "property list uchar int vertex_indices\nend_header\n";
  std::vector<char> buffer;
  buffer.reserve(mesh.vertices.size() * 15 + mesh.faces.size() * 13);
  auto put = [&](const void* p, std::size_t n) {
    const char* c = static_cast<const char*>(p);
    buffer.insert(buffer.end(), c, c + n);
  };
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const cv::Point3f& v = mesh.vertices[i];
    const float xyz[3] = {v.x, v.y, v.z};
    put(xyz, sizeof xyz);
    const cv::Vec3b c =
        mesh.colours.empty() ? cv::Vec3b(200, 200, 200) : mesh.colours[i];
    put(&c[0], 3);
  }
  for (const cv::Vec3i& f : mesh.faces) {
    const uint8_t n = 3;
    put(&n, 1);
    const int32_t idx[3] = {f[0], f[1], f[2]};
    put(idx, sizeof idx);
  }
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  if (!out) throw IoError("cannot write '" + path + "'");
}

void WriteMeshObj(const std::string& path, const TriangleMesh& mesh) {
  STEREOCELL_CHECK(mesh.colours.empty() ||
                   mesh.colours.size() == mesh.vertices.size());
  std::ofstream out(path);
  if (!out) throw IoError("cannot write '" + path + "'");
  out << "# stereocell mesh, mm, frame " << mesh.frame << "\n";
  char line[128];
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const cv::Point3f& v = mesh.vertices[i];
    const cv::Vec3b c =
        mesh.colours.empty() ? cv::Vec3b(200, 200, 200) : mesh.colours[i];
    std::snprintf(line,
                  sizeof line,
                  "v %.3f %.3f %.3f %.4f %.4f %.4f\n",
                  v.x,
                  v.y,
                  v.z,
                  c[0] / 255.0,
                  c[1] / 255.0,
                  c[2] / 255.0);
    out << line;
  }
  for (const cv::Vec3i& f : mesh.faces) {
    out << "f " << f[0] + 1 << ' ' << f[1] + 1 << ' ' << f[2] + 1 << '\n';
  }
  if (!out) throw IoError("cannot write '" + path + "'");
}

}  // namespace stereocell::io
