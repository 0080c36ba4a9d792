#pragma once
// What the sensor looks at: triangle meshes (in mm, in their own frame) placed by rigid poses.
// datasets/ builds these (procedural parts, bins, physics piles); raycast_sensor/ renders them.
// Repeated copies of one part share one mesh (rendered by instancing).

#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace fge::sensor {

struct TriangleMesh {
  std::string name;
  std::vector<Eigen::Vector3f> vertices;   // mm, in the mesh's own frame
  std::vector<Eigen::Vector3i> triangles;  // indices into vertices, counter-clockwise = outward
};

struct Instance {
  int mesh = 0;                                     // index into Scene::meshes
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();  // mesh frame -> world frame (mm)
  int instance_id = 0;  // written to the instance map; 0 is reserved for "nothing / background"
};

struct Scene {
  std::vector<TriangleMesh> meshes;
  std::vector<Instance> instances;
};

}  // namespace fge::sensor
