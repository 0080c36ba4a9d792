#include "fge/raycast_sensor/stl.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "fge/core/error.h"

namespace fge::sensor {
namespace {

struct VertexKey {
  float x, y, z;
  bool operator==(const VertexKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct VertexKeyHash {
  std::size_t operator()(const VertexKey& k) const {
    std::uint32_t b[3];
    std::memcpy(b, &k, sizeof b);
    return (std::size_t(b[0]) * 73856093u) ^ (std::size_t(b[1]) * 19349663u) ^ (std::size_t(b[2]) * 83492791u);
  }
};

class MeshBuilder {
 public:
  MeshBuilder(const std::string& path, float scale) : path_(path), scale_(scale) {}
  void add_triangle(const float (&v)[3][3]) {
    int idx[3];
    for (int c = 0; c < 3; ++c) {
      VertexKey key{v[c][0] * scale_, v[c][1] * scale_, v[c][2] * scale_};
      if (!std::isfinite(key.x) || !std::isfinite(key.y) || !std::isfinite(key.z))
        throw Error(path_, "non-finite vertex coordinate in triangle " + std::to_string(mesh_.triangles.size()));
      auto [it, inserted] = index_.try_emplace(key, static_cast<int>(mesh_.vertices.size()));
      if (inserted) mesh_.vertices.emplace_back(key.x, key.y, key.z);
      idx[c] = it->second;
    }
    // Triangles collapsed to a line or a point by merging carry no surface: skip them.
    if (idx[0] != idx[1] && idx[1] != idx[2] && idx[0] != idx[2]) mesh_.triangles.emplace_back(idx[0], idx[1], idx[2]);
  }
  TriangleMesh finish(const std::string& name) {
    if (mesh_.triangles.empty()) throw Error(path_, "STL file holds no (non-degenerate) triangles");
    mesh_.name = name;
    return std::move(mesh_);
  }

 private:
  std::string path_;
  float scale_;
  TriangleMesh mesh_;
  std::unordered_map<VertexKey, int, VertexKeyHash> index_;
};

std::string stem_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const auto dot = name.find_last_of('.');
  return dot == std::string::npos ? name : name.substr(0, dot);
}

}  // namespace

TriangleMesh load_stl(const std::string& path, float scale) {
  if (!(std::isfinite(scale) && scale > 0)) throw Error(path, "STL scale must be a positive number");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open STL file");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  MeshBuilder builder(path, scale);

  // Binary STL: 80-byte header, uint32 count, 50 bytes per triangle. Some binary files also start
  // with "solid", so the size test decides.
  if (bytes.size() >= 84) {
    std::uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, 4);
    if (bytes.size() == 84 + 50ull * count) {
      for (std::uint32_t t = 0; t < count; ++t) {
        float v[3][3];
        std::memcpy(v, bytes.data() + 84 + 50ull * t + 12, sizeof v);  // skip the stored normal
        builder.add_triangle(v);
      }
      return builder.finish(stem_of(path));
    }
  }
  const auto first = bytes.find_first_not_of(" \t\r\n");
  if (first == std::string::npos || bytes.compare(first, 5, "solid") != 0)
    throw Error(path, "not an STL file (binary size does not match its triangle count, and no ASCII 'solid' header)");

  std::istringstream text(bytes);
  std::string word;
  float v[3][3];
  int corner = 0;
  while (text >> word) {
    if (word == "vertex") {
      if (corner >= 3) throw Error(path, "ASCII STL facet with more than three vertices");
      if (!(text >> v[corner][0] >> v[corner][1] >> v[corner][2])) throw Error(path, "malformed ASCII STL vertex");
      ++corner;
    } else if (word == "endloop") {
      if (corner != 3) throw Error(path, "ASCII STL facet without three vertices");
      builder.add_triangle(v);
      corner = 0;
    }
  }
  return builder.finish(stem_of(path));
}

}  // namespace fge::sensor
