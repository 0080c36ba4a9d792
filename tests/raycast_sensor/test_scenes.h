#pragma once
// Scenes built in the tests themselves: a floor, boxes, and the default downward-looking sensor.

#include "fge/raycast_sensor/primitives.h"
#include "fge/raycast_sensor/sensor.h"

namespace fge::sensor::testing {

inline Instance place(int mesh, int id, const Eigen::Vector3f& at,
                      const Eigen::Matrix3f& rotation = Eigen::Matrix3f::Identity()) {
  Instance instance;
  instance.mesh = mesh;
  instance.instance_id = id;
  instance.pose.linear() = rotation;
  instance.pose.translation() = at;
  return instance;
}

// A 1 m floor at z = 0 (instance id 0, background).
inline Scene floor_scene() {
  Scene scene;
  scene.meshes.push_back(make_floor(1000.0f));
  scene.instances.push_back(place(0, 0, Eigen::Vector3f::Zero()));
  return scene;
}

// The floor plus a box (size_x, size_y, height) centred at (x, y), standing on the floor.
inline Scene box_on_floor(float size_x, float size_y, float height, int id = 7, float x = 0, float y = 0) {
  Scene scene = floor_scene();
  scene.meshes.push_back(make_box(size_x, size_y, height));
  scene.instances.push_back(place(1, id, Eigen::Vector3f(x, y, 0)));
  return scene;
}

// No noise, no quantisation, no random effects: the geometry alone.
inline SensorConfig ideal_config() {
  SensorConfig config;
  config.noise.enabled = false;
  config.quantisation = Quantisation::none;
  config.threads = 2;
  return config;
}

}  // namespace fge::sensor::testing
