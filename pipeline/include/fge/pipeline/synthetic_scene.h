#pragma once
// Synthetic depth maps made in code: boxes, lying cylinders and sloped blocks on a floor, seen
// by a pinhole camera looking straight down. The built-in default scene and the test scenes
// whose answers are known by geometry (no sensor noise, no shadows: that is raycast_sensor/).

#include <string>
#include <vector>

#include "fge/core/camera.h"
#include "fge/core/image.h"

namespace fge::pipeline {

struct SyntheticObject {
  enum class Kind { box, cylinder, wedge };
  Kind kind = Kind::box;
  // Centre of the footprint on the floor, in the sensor's x (right) and y (down), mm.
  double x_mm = 0, y_mm = 0;
  // box / wedge: footprint length along the axis, width across it; cylinder: length along the
  // axis, width = diameter.
  double length_mm = 0, width_mm = 0;
  // box: top height; wedge: height at the low end (-length/2 along the axis); cylinder: unused.
  double height_mm = 0;
  // wedge: height at the high end (+length/2 along the axis).
  double height2_mm = 0;
  // The axis direction, counter-clockwise as displayed (from +x towards -y), radians.
  double angle_rad = 0;
  // Surface height above the floor at ground point (X, Y) in mm, or a negative number outside.
  double surface_height(double X, double Y) const;
};

struct SyntheticScene {
  CameraIntrinsics camera;
  double floor_depth_mm = 350.0;
  std::vector<SyntheticObject> objects;
};

// z-depth in mm for every pixel (the floor where no object is).
Image<float> render_depth(const SyntheticScene& scene);

// The built-in default: 640x480, f = 600 px, floor at 350 mm, a few boxes and cylinders, some
// touching.
SyntheticScene builtin_scene();

// A 640x480 camera with f = 600 px, principal point at the image centre, depth_scale 0.1 mm.
CameraIntrinsics default_camera();

}  // namespace fge::pipeline
