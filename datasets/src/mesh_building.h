#pragma once
// Building blocks of the procedural part meshes (internal to datasets/): closed, outward-oriented
// triangle meshes from rings, prisms, annuli and swept tubes, and the convex pieces and capsules
// their collision shapes are made of.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "fge/datasets/parts.h"
#include "fge/raycast_sensor/scene.h"

namespace fge::datasets::detail {

using Polygon = std::vector<Eigen::Vector2f>;  // counter-clockwise in xy

// Accumulates a mesh; quads and fans are split so that counter-clockwise stays outward.
class MeshBuilder {
 public:
  int add(const Eigen::Vector3f& p) {
    mesh_.vertices.push_back(p);
    return static_cast<int>(mesh_.vertices.size()) - 1;
  }
  std::vector<int> add_ring(const Polygon& polygon, float z) {
    std::vector<int> ids;
    ids.reserve(polygon.size());
    for (const auto& p : polygon) ids.push_back(add({p.x(), p.y(), z}));
    return ids;
  }
  void triangle(int a, int b, int c) { mesh_.triangles.emplace_back(a, b, c); }
  // Wall between two rings of equal size: `lower` and `upper` run counter-clockwise (seen from
  // +z); outward = away from the axis unless `facing_axis`.
  void wall(const std::vector<int>& lower, const std::vector<int>& upper, bool facing_axis) {
    const std::size_t n = lower.size();
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = (i + 1) % n;
      if (facing_axis) {
        triangle(lower[i], upper[j], lower[j]);
        triangle(lower[i], upper[i], upper[j]);
      } else {
        triangle(lower[i], lower[j], upper[j]);
        triangle(lower[i], upper[j], upper[i]);
      }
    }
  }
  // A star-shaped cap fanned from ring[0]; normal +z when `up`, else -z.
  void cap(const std::vector<int>& ring, bool up) {
    for (std::size_t i = 1; i + 1 < ring.size(); ++i) {
      if (up) triangle(ring[0], ring[i], ring[i + 1]);
      else triangle(ring[0], ring[i + 1], ring[i]);
    }
  }
  // Annulus between matched outer and inner rings in one plane; normal +z when `up`.
  void annulus(const std::vector<int>& outer, const std::vector<int>& inner, bool up) {
    const std::size_t n = outer.size();
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = (i + 1) % n;
      if (up) {
        triangle(outer[i], outer[j], inner[j]);
        triangle(outer[i], inner[j], inner[i]);
      } else {
        triangle(outer[i], inner[j], outer[j]);
        triangle(outer[i], inner[i], inner[j]);
      }
    }
  }
  sensor::TriangleMesh take(std::string name) {
    mesh_.name = std::move(name);
    return std::move(mesh_);
  }

 private:
  sensor::TriangleMesh mesh_;
};

Polygon circle(double radius, int segments);
// A hexagon with flats facing +-x, sampled at the same angles as circle(., segments) so that
// rings of both can be stitched index by index; segments must be a multiple of 12 so that the
// corners (30 + 60k degrees) are among the samples.
Polygon hexagon(double across_flats, int segments);
Polygon rectangle(double x0, double y0, double x1, double y1);
std::vector<Eigen::Vector3f> prism_points(const Polygon& polygon, float z0, float z1);
// A solid prism of a star-shaped polygon (star centre at polygon[0]).
void add_prism(MeshBuilder& b, const Polygon& polygon, float z0, float z1);
// A ring prism (nut, washer, tube) and its convex pieces: groups of consecutive segments.
Part ring_part(const std::string& name, const Polygon& outer, const Polygon& inner, float z0, float z1);

// A part bent from round wire of `radius` (spring, hook): the mesh is the wire swept along
// `mesh_path` (mm; consecutive points distinct, the path never closer to itself than 2 radius
// apart, bends gentler than about 60 degrees per sample) with 8-gon rings on rotation-minimising
// frames and flat end caps, one closed outward surface; the collision shape is a chain of capsules
// of `radius` between consecutive points of `collision_path` (a coarser sampling of the same line),
// so other wires can slip between its turns and entangle.
Part wire_part(const std::string& name, const std::vector<Eigen::Vector3d>& mesh_path,
               const std::vector<Eigen::Vector3d>& collision_path, double radius);

}  // namespace fge::datasets::detail
