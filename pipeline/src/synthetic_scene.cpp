#include "fge/pipeline/synthetic_scene.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace fge::pipeline {

namespace {

// Ground point in the object's frame: u along the axis, v across it (axis at angle_rad
// counter-clockwise as displayed, i.e. direction (cos a, -sin a) in x-right / y-down).
double height_in_frame(const SyntheticObject& o, double X, double Y, double ca, double sa);

}  // namespace

double SyntheticObject::surface_height(double X, double Y) const {
  return height_in_frame(*this, X, Y, std::cos(angle_rad), std::sin(angle_rad));
}

namespace {

double height_in_frame(const SyntheticObject& o, double X, double Y, double ca, double sa) {
  const auto& [kind, x_mm, y_mm, length_mm, width_mm, height_mm, height2_mm, angle_rad] = o;
  const double dx = X - x_mm, dy = Y - y_mm;
  const double u = dx * ca - dy * sa;
  const double v = dx * sa + dy * ca;
  if (std::fabs(u) > length_mm / 2) return -1;
  switch (kind) {
    case SyntheticObject::Kind::box:
      return std::fabs(v) <= width_mm / 2 ? height_mm : -1;
    case SyntheticObject::Kind::wedge:
      if (std::fabs(v) > width_mm / 2) return -1;
      return height_mm + (height2_mm - height_mm) * (u / length_mm + 0.5);
    case SyntheticObject::Kind::cylinder: {
      const double r = width_mm / 2;
      if (std::fabs(v) > r) return -1;
      return r + std::sqrt(r * r - v * v);
    }
  }
  return -1;
}

}  // namespace

Image<float> render_depth(const SyntheticScene& scene) {
  const CameraIntrinsics& cam = scene.camera;
  Image<float> depth(cam.width, cam.height, static_cast<float>(scene.floor_depth_mm));
  struct Placed {
    const SyntheticObject* object;
    double ca, sa, reach;  // reach: radius of the footprint around its centre
  };
  std::vector<Placed> placed;
  for (const SyntheticObject& o : scene.objects)
    placed.push_back({&o, std::cos(o.angle_rad), std::sin(o.angle_rad), 0.5 * std::hypot(o.length_mm, o.width_mm)});
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const double rx = (x - cam.cx) / cam.fx, ry = (y - cam.cy) / cam.fy;
      // Fixed point along the ray: the depth whose ground point carries that height. Flat tops
      // converge in two steps; curved ones within a few hundredths of a millimetre in eight.
      double z = scene.floor_depth_mm;
      for (int iter = 0; iter < 8; ++iter) {
        double top = 0;
        const double X = z * rx, Y = z * ry;
        for (const Placed& p : placed) {
          if (std::fabs(X - p.object->x_mm) > p.reach || std::fabs(Y - p.object->y_mm) > p.reach) continue;
          top = std::max(top, height_in_frame(*p.object, X, Y, p.ca, p.sa));
        }
        z = scene.floor_depth_mm - top;
      }
      depth(x, y) = static_cast<float>(z);
    }
  }
  return depth;
}

CameraIntrinsics default_camera() {
  CameraIntrinsics c;
  c.width = 640;
  c.height = 480;
  c.fx = c.fy = 600.0;
  c.cx = 319.5;
  c.cy = 239.5;
  c.depth_scale = 0.1;
  return c;
}

SyntheticScene builtin_scene() {
  using K = SyntheticObject::Kind;
  SyntheticScene s;
  s.camera = default_camera();
  s.floor_depth_mm = 350.0;
  // Sizes of small industrial parts; the pixel pitch at the floor is 350 / 600 = 0.58 mm.
  s.objects = {
      {K::box, -60, -40, 40, 16, 12, 0, 0.3},       // a bar, slightly turned
      {K::box, -38, -20, 30, 14, 8, 0, 1.2},        // touching the bar's end, lower
      {K::cylinder, 40, -45, 50, 14, 0, 0, -0.5},   // a lying pin
      {K::box, 55, 30, 24, 24, 18, 0, 0.785},       // a tall square block
      {K::wedge, -30, 50, 44, 26, 6, 16, 0.0},      // a sloped block
      {K::box, 5, 5, 36, 10, 5, 0, 2.0},            // a thin plate
      {K::cylinder, 10, 62, 30, 10, 0, 0, 1.57},    // a small pin next to the wedge
  };
  return s;
}

}  // namespace fge::pipeline
