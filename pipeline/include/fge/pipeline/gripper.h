#pragma once
// Gripper models (paper section III-B, ALGORITHM.md section 2): a gripper is a physical
// description in millimetres; its two masks per orientation -- H_t (contact: where the target
// must be) and H_c (collision: where nothing may be) -- are rasterised analytically from it for
// a pixel pitch, a pixel being set when its centre lies inside the rotated shape.
//
// Angle convention (ALGORITHM.md section 8): theta is counter-clockwise as seen on the image
// displayed with y down, i.e. from +x towards -y. A point (gx, gy) of the gripper's own frame
// (gx along the closing direction, gy 90 degrees counter-clockwise from it) lands at the image
// offset  dx = gx cos(theta) - gy sin(theta),  dy = -(gx sin(theta) + gy cos(theta)).
// At theta = 0 a two-finger gripper's fingers close along the image x axis.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "fge/kernels/kernel.h"

namespace fge::pipeline {

enum class GripperType { two_finger, vacuum, three_finger_closing, three_finger_opening, mask_pair };

// Which target function scores the gripper (paper eq. 13 or 14).
enum class TargetFunction { multi_finger, vacuum };

struct GripperDescription {
  std::string name;
  GripperType type = GripperType::two_finger;
  TargetFunction target = TargetFunction::multi_finger;

  // d (paper eq. 2, 9): how far below the surface height h the gripper goes; 0 for vacuum.
  double depth_mm = 0.0;

  // two_finger: fingers of finger_thickness_mm (along the closing direction) by finger_width_mm
  // (across it), inner faces opening_mm apart. Contact = the gap between the fingers
  // (opening_mm x finger_width_mm); collision = the two finger footprints.
  // three_finger_closing: three fingers at 120 degrees, finger centres on a circle of diameter
  // opening_mm + finger_thickness_mm; contact = the disk of diameter opening_mm they close on;
  // collision = the finger footprints.
  // three_finger_opening: fingers inserted into a hole then opened outward; collision = the
  // finger footprints at the closed position (diameter opening_mm), which must be empty;
  // contact = the annulus from opening_mm to opening_mm + 2 * contact_band_mm, which the
  // part's wall must fill.
  double opening_mm = 0.0;
  double finger_width_mm = 0.0;
  double finger_thickness_mm = 0.0;
  double contact_band_mm = 0.0;

  // vacuum: a single pad; contact = disk of pad_diameter_mm; no collision region.
  double pad_diameter_mm = 0.0;
  // vacuum: S_t = ceil(contact_ratio * number of set contact pixels) (1 = the whole pad).
  double contact_ratio = 1.0;
  // multi-finger: contact when T >= t_min (paper: "there is contact").
  int contact_min_count = 1;

  // mask_pair: two PNG files (non-zero = set), centred on their centre pixel (odd sizes),
  // drawn at mask_pitch_mm per PNG pixel; rotated and rescaled by nearest neighbour.
  // An empty collision_png means no collision region.
  std::string contact_png;
  std::string collision_png;
  double mask_pitch_mm = 0.0;

  // Rotational symmetry period in radians: pi (two-finger), 2 pi / 3 (three-finger),
  // 2 pi (mask pair unless declared), any (vacuum disk).
  // 0 = the type's default (vacuum: 2 pi); build_gripper_model stores the period it used in
  // GripperModel::description.
  double period_rad = 0.0;
};

// One gripper at one pitch and N orientations: everything the count step needs.
struct GripperModel {
  GripperDescription description;
  double pitch_mm = 0.0;  // mm per pixel at the working distance
  std::vector<double> thetas;                  // theta_i = period * i / N
  std::vector<kernels::Mask> contact;          // H_t^i, N masks
  std::vector<kernels::Mask> collision;        // H_c^i, N masks; empty when there is no collision region
  std::vector<std::int32_t> contact_area;      // set pixels of H_t^i
  std::vector<std::int32_t> contact_threshold; // t_min (multi-finger) or S_t^i (vacuum), per orientation

  int orientations() const { return static_cast<int>(thetas.size()); }
  bool has_collision() const { return !collision.empty(); }
  // Largest half-size over all masks, in pixels: how far a mask reaches from its anchor.
  int radius_px() const;
};

// Parses a gripper description; `source` names it in errors (a file path).
GripperDescription gripper_from_json(const nlohmann::json& j, const std::string& source);
GripperDescription load_gripper(const std::string& path);
nlohmann::json to_json(const GripperDescription& g);

// Rasterises the masks. Throws fge::Error for orientations < 1, a non-positive pitch, or a
// gripper whose masks would exceed max_mask_px on a side.
// Contact regions are open (a pixel centre on the edge of the gap is not in it), collision
// regions closed (a centre on a finger's edge collides), so the two never share a pixel.
// Also throws for an invalid description, a contact (or declared collision) region with no
// pixel at this pitch, and unreadable, corrupt, even-sized or empty mask-pair PNGs.
GripperModel build_gripper_model(const GripperDescription& g, double pitch_mm, int orientations,
                                 int max_mask_px = 1023);

// Closed polygons outlining the gripper's contact and collision regions at angle theta, as
// offsets in pixels from the anchor in image coordinates (for drawing the best grasp).
struct GripperOutline {
  std::vector<std::vector<Eigen::Vector2d>> contact;
  std::vector<std::vector<Eigen::Vector2d>> collision;
};
GripperOutline gripper_outline(const GripperModel& model, double theta);

const char* to_string(GripperType t);

}  // namespace fge::pipeline
