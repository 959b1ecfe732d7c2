#include "stereocell/io/point_cloud_file.h"

#include "stereocell/core/error.h"
#include "stereocell/io/file_util.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

namespace stereocell::io {
namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  std::string tail = s.substr(s.size() - suffix.size());
  std::transform(tail.begin(), tail.end(), tail.begin(), [](unsigned char c) {
    return static_cast<char>(std::tolower(c));
  });
  return tail == suffix;
}

bool Finite(const cv::Point3f& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

std::vector<std::size_t> FiniteIndices(const PointSet& cloud) {
  STEREOCELL_CHECK(cloud.colours.empty() ||
                   cloud.colours.size() == cloud.points.size());
  std::vector<std::size_t> keep;
  keep.reserve(cloud.points.size());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    if (Finite(cloud.points[i])) keep.push_back(i);
  }
  return keep;
}

cv::Vec3b ColourOf(const PointSet& cloud, std::size_t i) {
  return cloud.has_colours() ? cloud.colours[i] : cv::Vec3b(255, 255, 255);
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw IoError("cannot write '" + path + "'");
}

std::string Number(float v) {
  char buffer[32];
  const auto r = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return std::string(buffer, r.ptr);
}

// ---- PLY -------------------------------------------------------------------

struct PlyProperty {
  std::string name;
  int size = 0;     // bytes
  char kind = 'f';  // 'f' float, 'i' signed, 'u' unsigned
};

bool PlyType(const std::string& type, PlyProperty* p) {
  static const struct {
    const char* name;
    int size;
    char kind;
  } kTypes[] = {{"char", 1, 'i'},
                {"int8", 1, 'i'},
                {"uchar", 1, 'u'},
                {"uint8", 1, 'u'},
                {"short", 2, 'i'},
                {"int16", 2, 'i'},
                {"ushort", 2, 'u'},
                {"uint16", 2, 'u'},
                {"int", 4, 'i'},
                {"int32", 4, 'i'},
                {"uint", 4, 'u'},
                {"uint32", 4, 'u'},
                {"float", 4, 'f'},
                {"float32", 4, 'f'},
                {"double", 8, 'f'},
                {"float64", 8, 'f'}};
  for (const auto& t : kTypes) {
    if (type == t.name) {
      p->size = t.size;
      p->kind = t.kind;
      return true;
    }
  }
  return false;
}

double ReadBinary(const char* at, const PlyProperty& p) {
  switch (p.size) {
    case 1:
      return p.kind == 'u' ? static_cast<double>(static_cast<uint8_t>(*at))
                           : static_cast<double>(static_cast<int8_t>(*at));
    case 2: {
      uint16_t v;
      std::memcpy(&v, at, 2);
      return p.kind == 'u' ? v : static_cast<int16_t>(v);
    }
    case 4: {
      if (p.kind == 'f') {
        float f;
        std::memcpy(&f, at, 4);
        return f;
      }
      uint32_t v;
      std::memcpy(&v, at, 4);
      return p.kind == 'u' ? static_cast<double>(v)
                           : static_cast<double>(static_cast<int32_t>(v));
    }
    default: {
      double d;
      std::memcpy(&d, at, 8);
      return d;
    }
  }
}

PointSet ReadPly(const std::string& path,
                 const std::string& data,
                 std::size_t* dropped) {
  std::istringstream header(data);
  std::string line;
  std::getline(header, line);
  if (line != "ply" && line != "ply\r") {
    throw InvalidInput::InFile(path, "is not a PLY file (no 'ply' line)");
  }
  std::string format;
  std::size_t vertices = 0;
  bool in_vertex = false, seen_vertex = false;
  std::vector<PlyProperty> props;
  std::size_t header_end = 0;
  while (std::getline(header, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "format") {
      words >> format;
    } else if (key == "element") {
      std::string name;
      long long count = -1;
      words >> name >> count;
      if (count < 0) {
        throw InvalidInput::InFile(path, "has a bad element line: " + line);
      }
      if (seen_vertex && in_vertex) in_vertex = false;
      if (name == "vertex") {
        if (seen_vertex) {
          throw InvalidInput::InFile(path, "has two vertex elements");
        }
        in_vertex = seen_vertex = true;
        vertices = static_cast<std::size_t>(count);
      } else {
        in_vertex = false;
        if (!seen_vertex && count > 0) {
          std::string message = "'";
          message += path;
          message += "': elements before 'vertex' (";
          message += name;
          message += ") are not supported";
          throw Unsupported(message);
        }
      }
    } else if (key == "property" && in_vertex) {
      std::string type, name;
      words >> type >> name;
      PlyProperty p;
      p.name = name;
      if (type == "list" || !PlyType(type, &p)) {
        throw InvalidInput::InFile(
            path, "has an unsupported vertex property: " + line);
      }
      props.push_back(p);
    } else if (key == "end_header") {
      // tellg() is -1 when the header line ends the file (no newline,
      // no body; found by fuzz_point_cloud): the body is empty then.
      const auto at = header.tellg();
      header_end = at < 0 ? data.size() : static_cast<std::size_t>(at);
      break;
    }
  }
  if (header_end == 0) {
    throw InvalidInput::InFile(path, "has no 'end_header' line");
  }
  if (format == "binary_big_endian") {
    throw Unsupported("'" + path + "': big-endian PLY is not supported");
  }
  if (format != "ascii" && format != "binary_little_endian") {
    throw InvalidInput::InFile(path,
                               "has an unknown PLY format '" + format + "'");
  }
  int ix = -1, iy = -1, iz = -1, ir = -1, ig = -1, ib = -1;
  for (int i = 0; i < static_cast<int>(props.size()); ++i) {
    const std::string& n = props[static_cast<std::size_t>(i)].name;
    if (n == "x") ix = i;
    if (n == "y") iy = i;
    if (n == "z") iz = i;
    if (n == "red" || n == "r") ir = i;
    if (n == "green" || n == "g") ig = i;
    if (n == "blue" || n == "b") ib = i;
  }
  if (ix < 0 || iy < 0 || iz < 0) {
    throw InvalidInput::InFile(path, "has no x, y, z vertex properties");
  }
  const bool colour = ir >= 0 && ig >= 0 && ib >= 0;
  auto channel = [&](double v, const PlyProperty& p) {
    if (p.kind == 'f') v *= 255.0;  // float colours are in [0, 1]
    return cv::saturate_cast<uchar>(v);
  };
  PointSet cloud;
  std::size_t bad = 0;
  auto add = [&](const std::vector<double>& v) {
    const cv::Point3f p(static_cast<float>(v[static_cast<std::size_t>(ix)]),
                        static_cast<float>(v[static_cast<std::size_t>(iy)]),
                        static_cast<float>(v[static_cast<std::size_t>(iz)]));
    if (!Finite(p)) {
      ++bad;
      return;
    }
    cloud.points.push_back(p);
    if (colour) {
      cloud.colours.emplace_back(channel(v[static_cast<std::size_t>(ir)],
                                         props[static_cast<std::size_t>(ir)]),
                                 channel(v[static_cast<std::size_t>(ig)],
                                         props[static_cast<std::size_t>(ig)]),
                                 channel(v[static_cast<std::size_t>(ib)],
                                         props[static_cast<std::size_t>(ib)]));
    }
  };
  std::vector<double> values(props.size());
  if (format == "binary_little_endian") {
    std::size_t record = 0;
    for (const auto& p : props) record += static_cast<std::size_t>(p.size);
    const std::size_t body = data.size() - header_end;
    if (record == 0 || body / record < vertices) {
      throw InvalidInput::InFile(
          path,
          "is truncated: the header promises " + std::to_string(vertices) +
              " vertices of " + std::to_string(record) + " bytes, the file " +
              "holds " + std::to_string(body) + " bytes after the header");
    }
    cloud.points.reserve(vertices);
    const char* at = data.data() + header_end;
    for (std::size_t v = 0; v < vertices; ++v) {
      for (std::size_t k = 0; k < props.size(); ++k) {
        values[k] = ReadBinary(at, props[k]);
        at += props[k].size;
      }
      add(values);
    }
  } else if (format == "ascii") {
    std::istringstream body(data.substr(header_end));
    for (std::size_t v = 0; v < vertices; ++v) {
      if (!std::getline(body, line)) {
        throw InvalidInput::InFile(
            path,
            "is truncated: vertex " + std::to_string(v + 1) + " of " +
                std::to_string(vertices) + " is missing");
      }
      std::istringstream words(line);
      for (std::size_t k = 0; k < props.size(); ++k) {
        std::string token;
        if (!(words >> token)) {
          throw InvalidInput::InFile(path,
                                     "vertex " + std::to_string(v + 1) +
                                         " has too few values: " + line);
        }
        char* end = nullptr;
        values[k] = std::strtod(token.c_str(), &end);
        if (end == token.c_str()) {
          throw InvalidInput::InFile(
              path,
              "vertex " + std::to_string(v + 1) +
                  " has a value that is not a number: " + token);
        }
      }
      add(values);
    }
  } else if (format == "binary_big_endian") {
    throw Unsupported("'" + path + "': big-endian PLY is not supported");
  } else {
    throw InvalidInput::InFile(path,
                               "has an unknown PLY format '" + format + "'");
  }
  if (dropped != nullptr) *dropped = bad;
  return cloud;
}

std::size_t WritePly(const std::string& path,
                     const PointSet& cloud,
                     bool ascii) {
  const std::vector<std::size_t> keep = FiniteIndices(cloud);
  std::string out =
      std::string("ply\nformat ") +
      (ascii ? "ascii 1.0" : "binary_little_endian 1.0") +
      "\ncomment stereocell, millimetres, frame " + cloud.frame +
      "\nelement vertex " + std::to_string(keep.size()) +
      "\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "end_header\n";
  out.reserve(out.size() + keep.size() * (ascii ? 40 : 15));
  for (std::size_t i : keep) {
    const cv::Point3f& p = cloud.points[i];
    const cv::Vec3b c = ColourOf(cloud, i);
    if (ascii) {
      out += Number(p.x) + ' ' + Number(p.y) + ' ' + Number(p.z) + ' ' +
             std::to_string(c[0]) + ' ' + std::to_string(c[1]) + ' ' +
             std::to_string(c[2]) + '\n';
    } else {
      char record[15];
      std::memcpy(record, &p.x, 4);  // x86-64 and ARM64 are little-endian
      std::memcpy(record + 4, &p.y, 4);
      std::memcpy(record + 8, &p.z, 4);
      record[12] = static_cast<char>(c[0]);
      record[13] = static_cast<char>(c[1]);
      record[14] = static_cast<char>(c[2]);
      out.append(record, 15);
    }
  }
  WriteText(path, out);
  return keep.size();
}

// ---- XYZ -------------------------------------------------------------------

PointSet ReadXyz(const std::string& path,
                 const std::string& data,
                 std::size_t* dropped) {
  PointSet cloud;
  std::size_t bad = 0, number = 0;
  int columns = -1;
  std::istringstream in(data);
  std::string line;
  while (std::getline(in, line)) {
    ++number;
    const std::size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    std::istringstream words(line);
    std::vector<double> v;
    std::string token;
    while (words >> token) {
      char* end = nullptr;
      const double d = std::strtod(token.c_str(), &end);
      if (end == token.c_str()) {
        throw InvalidInput::InFile(path,
                                   "line " + std::to_string(number) + ": '" +
                                       token + "' is not a number");
      }
      v.push_back(d);
    }
    const int n = static_cast<int>(v.size());
    if (n != 3 && n != 6) {
      throw InvalidInput::InFile(path,
                                 "line " + std::to_string(number) + " has " +
                                     std::to_string(n) +
                                     " values (x y z or x y z r g b)");
    }
    if (columns < 0) columns = n;
    if (n != columns) {
      throw InvalidInput::InFile(
          path,
          "line " + std::to_string(number) + " has " + std::to_string(n) +
              " values, the first had " + std::to_string(columns));
    }
    const cv::Point3f p(static_cast<float>(v[0]),
                        static_cast<float>(v[1]),
                        static_cast<float>(v[2]));
    if (!Finite(p)) {
      ++bad;
      continue;
    }
    cloud.points.push_back(p);
    if (n == 6) {
      cloud.colours.emplace_back(cv::saturate_cast<uchar>(v[3]),
                                 cv::saturate_cast<uchar>(v[4]),
                                 cv::saturate_cast<uchar>(v[5]));
    }
  }
  if (dropped != nullptr) *dropped = bad;
  return cloud;
}

std::size_t WriteXyz(const std::string& path, const PointSet& cloud) {
  const std::vector<std::size_t> keep = FiniteIndices(cloud);
  std::string out;
  out.reserve(keep.size() * 40);
  for (std::size_t i : keep) {
    const cv::Point3f& p = cloud.points[i];
    const cv::Vec3b c = ColourOf(cloud, i);
    out += Number(p.x) + ' ' + Number(p.y) + ' ' + Number(p.z) + ' ' +
           std::to_string(c[0]) + ' ' + std::to_string(c[1]) + ' ' +
           std::to_string(c[2]) + '\n';
  }
  WriteText(path, out);
  return keep.size();
}

// ---- PCD -------------------------------------------------------------------

float PackRgb(const cv::Vec3b& c) {
  const uint32_t v = (static_cast<uint32_t>(c[0]) << 16) |
                     (static_cast<uint32_t>(c[1]) << 8) | c[2];
  float f;
  std::memcpy(&f, &v, 4);
  return f;
}

cv::Vec3b UnpackRgb(uint32_t v) {
  return {static_cast<uchar>((v >> 16) & 0xFF),
          static_cast<uchar>((v >> 8) & 0xFF),
          static_cast<uchar>(v & 0xFF)};
}

std::size_t WritePcd(const std::string& path,
                     const PointSet& cloud,
                     bool ascii) {
  const std::vector<std::size_t> keep = FiniteIndices(cloud);
  const std::string n = std::to_string(keep.size());
  std::string out =
      "# .PCD v0.7 - stereocell, millimetres, frame " + cloud.frame +
      "\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\n"
      "COUNT 1 1 1 1\nWIDTH " +
      n +
      "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
      "POINTS " +
      n + "\nDATA " + (ascii ? "ascii" : "binary") + "\n";
  for (std::size_t i : keep) {
    const cv::Point3f& p = cloud.points[i];
    const float rgb = PackRgb(ColourOf(cloud, i));
    if (ascii) {
      // PCL writes the packed colour as the float it is; 9 digits give the
      // same bits back.
      char value[32];
      std::snprintf(value, sizeof(value), "%.9g", rgb);
      out += Number(p.x) + ' ' + Number(p.y) + ' ' + Number(p.z) + ' ' + value +
             '\n';
    } else {
      char record[16];
      std::memcpy(record, &p.x, 4);
      std::memcpy(record + 4, &p.y, 4);
      std::memcpy(record + 8, &p.z, 4);
      std::memcpy(record + 12, &rgb, 4);
      out.append(record, 16);
    }
  }
  WriteText(path, out);
  return keep.size();
}

PointSet ReadPcd(const std::string& path,
                 const std::string& data,
                 std::size_t* dropped) {
  std::istringstream header(data);
  std::string line;
  std::vector<std::string> fields;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  long long points = -1;
  std::string kind;
  std::size_t header_end = 0;
  while (std::getline(header, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string key;
    words >> key;
    std::string token;
    if (key == "FIELDS") {
      while (words >> token) fields.push_back(token);
    } else if (key == "SIZE") {
      while (words >> token) sizes.push_back(std::atoi(token.c_str()));
    } else if (key == "TYPE") {
      while (words >> token) types.push_back(token.empty() ? '?' : token[0]);
    } else if (key == "COUNT") {
      while (words >> token) counts.push_back(std::atoi(token.c_str()));
    } else if (key == "POINTS") {
      words >> points;
    } else if (key == "DATA") {
      words >> kind;
      // tellg() is -1 when the header line ends the file (no newline,
      // no body; found by fuzz_point_cloud): the body is empty then.
      const auto at = header.tellg();
      header_end = at < 0 ? data.size() : static_cast<std::size_t>(at);
      break;
    }
  }
  if (header_end == 0 || points < 0 || fields.empty()) {
    throw InvalidInput::InFile(
        path, "is not a PCD file (no FIELDS, POINTS or DATA line)");
  }
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (sizes.size() != fields.size() || types.size() != fields.size() ||
      counts.size() != fields.size()) {
    throw InvalidInput::InFile(
        path, "has FIELDS, SIZE, TYPE and COUNT of different lengths");
  }
  int ix = -1, iy = -1, iz = -1, ic = -1;
  std::vector<std::size_t> offset(fields.size());
  std::size_t record = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (sizes[i] != 1 && sizes[i] != 2 && sizes[i] != 4 && sizes[i] != 8) {
      throw InvalidInput::InFile(
          path, "has a field size of " + std::to_string(sizes[i]));
    }
    if (counts[i] < 1) {
      throw InvalidInput::InFile(path, "has a field count below 1");
    }
    offset[i] = record;
    record += static_cast<std::size_t>(sizes[i] * counts[i]);
    const int k = static_cast<int>(i);
    if (fields[i] == "x") ix = k;
    if (fields[i] == "y") iy = k;
    if (fields[i] == "z") iz = k;
    if (fields[i] == "rgb" || fields[i] == "rgba") ic = k;
  }
  if (ix < 0 || iy < 0 || iz < 0) {
    throw InvalidInput::InFile(path, "has no x, y, z fields");
  }
  auto as_property = [&](std::size_t i) {
    PlyProperty p;
    p.size = sizes[i];
    p.kind = types[i] == 'F' ? 'f' : types[i] == 'U' ? 'u' : 'i';
    return p;
  };
  PointSet cloud;
  std::size_t bad = 0;
  const auto n = static_cast<std::size_t>(points);
  auto add = [&](const cv::Point3f& p, bool has_colour, uint32_t rgb) {
    if (!Finite(p)) {
      ++bad;
      return;
    }
    cloud.points.push_back(p);
    if (has_colour) cloud.colours.push_back(UnpackRgb(rgb));
  };
  if (kind == "binary") {
    const std::size_t body = data.size() - header_end;
    if (record == 0 || body / record < n) {
      throw InvalidInput::InFile(
          path,
          "is truncated: POINTS " + std::to_string(n) + " of " +
              std::to_string(record) + " bytes, the file holds " +
              std::to_string(body) + " bytes after the header");
    }
    cloud.points.reserve(n);
    const char* base = data.data() + header_end;
    for (std::size_t v = 0; v < n; ++v) {
      const char* at = base + v * record;
      const auto coord = [&](int i) {
        const auto k = static_cast<std::size_t>(i);
        return static_cast<float>(ReadBinary(at + offset[k], as_property(k)));
      };
      uint32_t rgb = 0;
      if (ic >= 0) {
        std::memcpy(&rgb, at + offset[static_cast<std::size_t>(ic)], 4);
      }
      add({coord(ix), coord(iy), coord(iz)}, ic >= 0, rgb);
    }
  } else if (kind == "ascii") {
    std::istringstream body(data.substr(header_end));
    std::size_t total = 0;
    for (int c : counts) total += static_cast<std::size_t>(c);
    for (std::size_t v = 0; v < n; ++v) {
      if (!std::getline(body, line)) {
        throw InvalidInput::InFile(path,
                                   "is truncated: point " +
                                       std::to_string(v + 1) + " of " +
                                       std::to_string(n) + " is missing");
      }
      std::istringstream words(line);
      std::vector<std::string> tokens;
      std::string token;
      while (words >> token) tokens.push_back(token);
      if (tokens.size() < total) {
        throw InvalidInput::InFile(
            path,
            "point " + std::to_string(v + 1) + " has too few values: " + line);
      }
      std::size_t column = 0;
      std::vector<std::size_t> first(fields.size());
      for (std::size_t i = 0; i < fields.size(); ++i) {
        first[i] = column;
        column += static_cast<std::size_t>(counts[i]);
      }
      auto value = [&](int i) {
        return std::strtod(tokens[first[static_cast<std::size_t>(i)]].c_str(),
                           nullptr);
      };
      uint32_t rgb = 0;
      if (ic >= 0) {
        const std::string& t = tokens[first[static_cast<std::size_t>(ic)]];
        if (types[static_cast<std::size_t>(ic)] == 'F') {
          const float f = std::strtof(t.c_str(), nullptr);
          std::memcpy(&rgb, &f, 4);
        } else {
          rgb = static_cast<uint32_t>(std::strtoul(t.c_str(), nullptr, 10));
        }
      }
      add({static_cast<float>(value(ix)),
           static_cast<float>(value(iy)),
           static_cast<float>(value(iz))},
          ic >= 0,
          rgb);
    }
  } else {
    throw Unsupported("'" + path + "': PCD DATA '" + kind +
                      "' is not supported (ascii or binary)");
  }
  if (dropped != nullptr) *dropped = bad;
  return cloud;
}

}  // namespace

CloudFormat CloudFormatFor(const std::string& path, bool ascii) {
  if (EndsWith(path, ".ply")) {
    return ascii ? CloudFormat::kPlyAscii : CloudFormat::kPlyBinary;
  }
  if (EndsWith(path, ".xyz")) return CloudFormat::kXyz;
  if (EndsWith(path, ".pcd")) {
    return ascii ? CloudFormat::kPcdAscii : CloudFormat::kPcdBinary;
  }
  throw InvalidConfiguration("'" + path +
                             "': a cloud file ends in .ply, .xyz or .pcd");
}

std::size_t WritePointSet(const std::string& path,
                          const PointSet& cloud,
                          CloudFormat format) {
  switch (format) {
    case CloudFormat::kPlyBinary:
      return WritePly(path, cloud, false);
    case CloudFormat::kPlyAscii:
      return WritePly(path, cloud, true);
    case CloudFormat::kXyz:
      return WriteXyz(path, cloud);
    case CloudFormat::kPcdBinary:
      return WritePcd(path, cloud, false);
    case CloudFormat::kPcdAscii:
      return WritePcd(path, cloud, true);
  }
  return 0;
}

PointSet ReadPointSet(const std::string& path, std::size_t* dropped) {
  const CloudFormat format = CloudFormatFor(path, false);
  const std::string data = ReadFile(path);
  if (data.empty()) throw InvalidInput::InFile(path, "is empty");
  switch (format) {
    case CloudFormat::kPlyBinary:
    case CloudFormat::kPlyAscii:
      return ReadPly(path, data, dropped);
    case CloudFormat::kXyz:
      return ReadXyz(path, data, dropped);
    default:
      return ReadPcd(path, data, dropped);
  }
}

}  // namespace stereocell::io
