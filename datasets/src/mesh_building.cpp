#include "mesh_building.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

namespace fge::datasets::detail {

Polygon circle(double radius, int segments) {
  Polygon p;
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * std::numbers::pi * i / segments;
    p.emplace_back(static_cast<float>(radius * std::cos(a)), static_cast<float>(radius * std::sin(a)));
  }
  return p;
}

Polygon hexagon(double across_flats, int segments) {
  Polygon p;
  const double apothem = 0.5 * across_flats;
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * std::numbers::pi * i / segments;
    // Angle to the nearest flat normal (flat normals at multiples of 60 degrees).
    const double sector = std::numbers::pi / 3.0;
    const double off = a - sector * std::round(a / sector);
    const double r = apothem / std::cos(off);
    p.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)));
  }
  return p;
}

Polygon rectangle(double x0, double y0, double x1, double y1) {
  return {{float(x0), float(y0)}, {float(x1), float(y0)}, {float(x1), float(y1)}, {float(x0), float(y1)}};
}

std::vector<Eigen::Vector3f> prism_points(const Polygon& polygon, float z0, float z1) {
  std::vector<Eigen::Vector3f> pts;
  for (const auto& p : polygon) {
    pts.emplace_back(p.x(), p.y(), z0);
    pts.emplace_back(p.x(), p.y(), z1);
  }
  return pts;
}

void add_prism(MeshBuilder& b, const Polygon& polygon, float z0, float z1) {
  const auto lower = b.add_ring(polygon, z0);
  const auto upper = b.add_ring(polygon, z1);
  b.wall(lower, upper, false);
  b.cap(lower, false);
  b.cap(upper, true);
}

Part ring_part(const std::string& name, const Polygon& outer, const Polygon& inner, float z0, float z1) {
  MeshBuilder b;
  const auto outer_lower = b.add_ring(outer, z0);
  const auto outer_upper = b.add_ring(outer, z1);
  const auto inner_lower = b.add_ring(inner, z0);
  const auto inner_upper = b.add_ring(inner, z1);
  b.wall(outer_lower, outer_upper, false);
  b.wall(inner_lower, inner_upper, true);
  b.annulus(outer_upper, inner_upper, true);
  b.annulus(outer_lower, inner_lower, false);
  Part part;
  part.mesh = b.take(name);
  const int n = static_cast<int>(outer.size());
  // At most 8 pieces: each a 45-degree sector, whose hull fills the hole's edge by 1 - cos 22.5 deg
  // = 8 % of the hole's radius (0.2 mm for the default nut), so the hole stays open for other
  // parts; a ring-ring contact tests 64 piece pairs instead of 256 with 16 pieces (the narrow phase
  // between compounds was 61 % of the pile's CPU time).
  const int per_piece = std::max(1, (n + 7) / 8);
  for (int start = 0; start < n; start += per_piece) {
    std::vector<Eigen::Vector3f> piece;
    for (int k = start; k <= std::min(start + per_piece, n); ++k) {
      const int i = k % n;
      for (const auto* ring : {&outer, &inner}) {
        piece.emplace_back((*ring)[i].x(), (*ring)[i].y(), z0);
        piece.emplace_back((*ring)[i].x(), (*ring)[i].y(), z1);
      }
    }
    part.convex_pieces.push_back(std::move(piece));
  }
  return part;
}

namespace {

void add_swept_wire(MeshBuilder& b, const std::vector<Eigen::Vector3d>& path, double radius, int sides) {
  const std::size_t n = path.size();
  // Tangents: the mean of the adjacent segment directions (the segment's own at the ends).
  std::vector<Eigen::Vector3d> tangents(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d in = i > 0 ? (path[i] - path[i - 1]).normalized() : Eigen::Vector3d::Zero();
    const Eigen::Vector3d out = i + 1 < n ? (path[i + 1] - path[i]).normalized() : Eigen::Vector3d::Zero();
    tangents[i] = (in + out).normalized();
  }
  // Rotation-minimising frames: the first normal is any perpendicular, then carried along.
  Eigen::Vector3d normal = tangents[0].unitOrthogonal();
  std::vector<std::vector<int>> rings;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) normal = (Eigen::Quaterniond::FromTwoVectors(tangents[i - 1], tangents[i]) * normal).normalized();
    const Eigen::Vector3d binormal = tangents[i].cross(normal);
    std::vector<int> ring;
    // Counter-clockwise about the tangent, as MeshBuilder::wall expects of rings along +z.
    for (int k = 0; k < sides; ++k) {
      const double a = 2.0 * std::numbers::pi * k / sides;
      ring.push_back(b.add((path[i] + radius * (std::cos(a) * normal + std::sin(a) * binormal)).cast<float>()));
    }
    rings.push_back(std::move(ring));
  }
  for (std::size_t i = 0; i + 1 < n; ++i) b.wall(rings[i], rings[i + 1], false);
  b.cap(rings.front(), false);
  b.cap(rings.back(), true);
}

std::vector<CapsulePiece> capsule_chain(const std::vector<Eigen::Vector3d>& path, double radius) {
  std::vector<CapsulePiece> capsules;
  for (std::size_t i = 0; i + 1 < path.size(); ++i)
    capsules.push_back({path[i].cast<float>(), path[i + 1].cast<float>(), static_cast<float>(radius)});
  return capsules;
}

}  // namespace

Part wire_part(const std::string& name, const std::vector<Eigen::Vector3d>& mesh_path,
               const std::vector<Eigen::Vector3d>& collision_path, double radius) {
  constexpr int kWireSides = 8;
  MeshBuilder b;
  add_swept_wire(b, mesh_path, radius, kWireSides);
  Part part;
  part.mesh = b.take(name);
  part.capsules = capsule_chain(collision_path, radius);
  return part;
}

}  // namespace fge::datasets::detail
