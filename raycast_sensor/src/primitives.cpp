#include "fge/raycast_sensor/primitives.h"

#include <cmath>
#include <numbers>

#include "fge/core/error.h"

namespace fge::sensor {

TriangleMesh make_box(float size_x, float size_y, float size_z) {
  if (!(size_x > 0 && size_y > 0 && size_z > 0)) throw Error("make_box", "box sizes must be positive");
  TriangleMesh mesh;
  mesh.name = "box";
  const float hx = 0.5f * size_x, hy = 0.5f * size_y;
  for (int i = 0; i < 8; ++i)
    mesh.vertices.emplace_back((i & 1) ? hx : -hx, (i & 2) ? hy : -hy, (i & 4) ? size_z : 0.0f);
  // Two triangles per face, counter-clockwise seen from outside.
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    mesh.triangles.emplace_back(f[0], f[1], f[2]);
    mesh.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return mesh;
}

TriangleMesh make_cylinder(float radius, float height, int segments) {
  if (!(radius > 0 && height > 0) || segments < 3)
    throw Error("make_cylinder", "radius and height must be positive and segments at least 3");
  TriangleMesh mesh;
  mesh.name = "cylinder";
  mesh.vertices.emplace_back(0.0f, 0.0f, 0.0f);     // 0: bottom centre
  mesh.vertices.emplace_back(0.0f, 0.0f, height);  // 1: top centre
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * std::numbers::pi * i / segments;
    const float x = static_cast<float>(radius * std::cos(a)), y = static_cast<float>(radius * std::sin(a));
    mesh.vertices.emplace_back(x, y, 0.0f);    // 2 + 2i
    mesh.vertices.emplace_back(x, y, height);  // 3 + 2i
  }
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    const int b0 = 2 + 2 * i, t0 = 3 + 2 * i, b1 = 2 + 2 * j, t1 = 3 + 2 * j;
    mesh.triangles.emplace_back(0, b1, b0);  // bottom faces -z
    mesh.triangles.emplace_back(1, t0, t1);  // top faces +z
    mesh.triangles.emplace_back(b0, b1, t1);
    mesh.triangles.emplace_back(b0, t1, t0);
  }
  return mesh;
}

TriangleMesh make_floor(float size) {
  if (!(size > 0)) throw Error("make_floor", "floor size must be positive");
  TriangleMesh mesh;
  mesh.name = "floor";
  const float h = 0.5f * size;
  mesh.vertices = {{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  return mesh;
}

}  // namespace fge::sensor
