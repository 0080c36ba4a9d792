#pragma once
// The shapes gripper regions are made of, in the gripper frame (mm): gx along the closing
// direction, gy 90 degrees counter-clockwise from it, origin at the grasp point. Masks, overlay
// outlines and sizes are all derived from these (gripper.cpp), never drawn by hand per type.

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "fge/core/image.h"

namespace fge::pipeline {

// A binary picture drawn at its own pitch (a mask pair's PNG): pixel (u, v) covers the square of
// side pitch_mm around gx = (u - cu) pitch_mm, gy = -(v - cv) pitch_mm (rows run down, gy up).
struct RasterShape {
  Image<std::uint8_t> bits;  // 0 / 1
  int cu = 0, cv = 0;        // the anchor pixel (the centre of an odd-sized picture)
  double pitch_mm = 0.0;
};

// One piece of a region, in the gripper frame. A region is the union of its pieces.
struct GripperShape {
  enum class Kind { box, disk, annulus, raster };
  Kind kind = Kind::box;
  double cx = 0.0, cy = 0.0;              // centre (box, disk, annulus), mm
  double axis = 0.0;                      // box: angle of its first side from +gx, rad
  double cos_axis = 1.0, sin_axis = 0.0;  // box: cached (the per-pixel test is the hot loop)
  double half_a = 0.0, half_b = 0.0;      // box: half sides along / across `axis`
  double r_in = 0.0, r_out = 0.0;         // disk: r_out; annulus: r_in < r <= r_out
  std::shared_ptr<const RasterShape> raster;  // raster: nearest neighbour into the picture

  static GripperShape box(double cx, double cy, double axis, double half_a, double half_b);
  static GripperShape disk(double radius, double cx = 0.0, double cy = 0.0);
  static GripperShape annulus(double r_in, double r_out, double cx = 0.0, double cy = 0.0);
  static GripperShape picture(std::shared_ptr<const RasterShape> raster);

  // Whether the point lies inside. `closed`: the boundary counts as inside (collision regions);
  // otherwise it does not (contact regions). A tolerance of 1e-9 mm makes points on an edge in
  // exact arithmetic decide alike at every angle. A raster ignores `closed`.
  bool contains(double gx, double gy, bool closed) const;
  // Whether the point lies within `margin_mm` (>= 0) of the shape (closed): the shape grown by a
  // disk of that radius (a box gets rounded corners). margin 0 is contains(gx, gy, true).
  bool within(double gx, double gy, double margin_mm) const;
  // The farthest any point of the shape lies from the gripper origin (a bound for every angle).
  double reach_mm() const;
  // [min, max] of gx over the shape (its extent along the closing direction).
  std::pair<double, double> extent_along_closing_mm() const;
  // Closed polygons outlining the shape in the gripper frame, mm (an annulus gives two circles,
  // a raster the outer contours of its set pixels).
  std::vector<std::vector<Eigen::Vector2d>> outline_mm() const;
};

struct GripperRegions {
  std::vector<GripperShape> contact;    // H_t: must not be empty
  std::vector<GripperShape> collision;  // H_c: empty = the type has no collision region
};

// Three (or `count`) boxes at equal angles around the origin, box k at angle 2 pi k / count from
// +gx, centred at `centre_radius`, `radial` long along the radius and `tangential` across it.
std::vector<GripperShape> radial_boxes(int count, double centre_radius, double radial, double tangential);

}  // namespace fge::pipeline
