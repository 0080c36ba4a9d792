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
//
// Types are registered by name (gripper_type.h): two_finger, vacuum, three_finger_closing,
// three_finger_opening, mask_pair. Each type's own dimensions live in its parameter struct,
// declared in fge/pipeline/grippers/<type>.h with a typed accessor, e.g.
//   const TwoFingerDimensions& d = two_finger_dimensions(description);  // d.opening_mm ...

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "fge/kernels/kernel.h"
#include "fge/pipeline/gripper_shape.h"

namespace fge::pipeline {

// Which target function scores the gripper (paper eq. 13 or 14).
enum class TargetFunction { multi_finger, vacuum };
const char* to_string(TargetFunction t);

// A type's own parameters (TwoFingerDimensions, VacuumDimensions, ...: plain structs), held
// behind this base by GripperDescription.
struct GripperParameters {
  virtual ~GripperParameters() = default;
};
template <class T>
struct GripperParametersOf final : GripperParameters {
  explicit GripperParametersOf(T v) : value(std::move(v)) {}
  T value;
};

struct GripperDescription {
  std::string name;
  std::string type;  // a registered type name (gripper_type.h)
  TargetFunction target = TargetFunction::multi_finger;

  // d (paper eq. 2, 9): how far below the surface height h the gripper goes; 0 for vacuum.
  double depth_mm = 0.0;

  // vacuum target: S_t = ceil(contact_ratio * number of set contact pixels) (1 = the whole pad).
  double contact_ratio = 1.0;
  // multi-finger target: contact when T >= t_min (paper: "there is contact").
  int contact_min_count = 1;

  // Clearance of the collision region, mm: H_c^i also holds every pixel whose centre lies within
  // this distance of the collision shapes (grown by a disk, rounded corners), unless it is a pixel
  // of the contact region H_t^i. Pixel centres sample the footprint, so a part reaching under a finger by
  // less than a pixel can fall between them; the margin makes the planner keep that clearance.
  // It changes the masks only (every kernel counts the same masks). The judge uses the real finger.
  // Ignored by a gripper without a collision region. 0 = the bare shapes.
  double collision_margin_mm = kDefaultCollisionMarginMm;
  static constexpr double kDefaultCollisionMarginMm = 0.0;

  // Rotational symmetry period in radians, in (0, 2 pi]; 0 = the type's default (two-finger pi,
  // three-finger 2 pi / 3, vacuum and mask pair 2 pi). build_gripper_model stores the period it
  // used in GripperModel::description.
  double period_rad = 0.0;

  // The type's own dimensions (immutable, shared between copies); set by the type's reader or
  // by its builder function (two_finger_gripper(...), vacuum_gripper(...), ...).
  std::shared_ptr<const GripperParameters> parameters;

  // The parameters as the type's struct; throws fge::Error when they are of another type.
  template <class T>
  const T& parameters_as() const {
    if (const auto* p = dynamic_cast<const GripperParametersOf<T>*>(parameters.get())) return p->value;
    throw_wrong_parameters();
  }
  template <class T>
  void set_parameters(T value) {
    parameters = std::make_shared<const GripperParametersOf<T>>(std::move(value));
  }

 private:
  [[noreturn]] void throw_wrong_parameters() const;
};

// One gripper at one pitch and N orientations: everything the count step needs.
struct GripperModel {
  GripperDescription description;
  double pitch_mm = 0.0;  // mm per pixel at the working distance
  GripperRegions regions;                      // the shapes the masks and outlines come from
  // The contact region's extent along the closing direction, mm (two-finger: the opening;
  // vacuum: the pad diameter): what options relative to the gripper are measured against.
  double contact_width_mm = 0.0;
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

// Parses a gripper description; `source` names it in errors (a file path). Relative file names
// inside it (a mask pair's PNGs) are taken relative to `folder` (empty: as given). Unknown keys
// are errors, except "comment" and keys starting with '_'.
GripperDescription gripper_from_json(const nlohmann::json& j, const std::string& source,
                                     const std::string& folder = "");
// Reads a gripper file; relative file names inside it are relative to its folder.
GripperDescription load_gripper(const std::string& path);
// The JSON form gripper_from_json reads (recorded in grasps.json).
nlohmann::json to_json(const GripperDescription& g);
// Checks a description (its type's rules and the shared ones); throws fge::Error naming `source`.
void validate(const GripperDescription& g, const std::string& source);
// "gripper 'name'" (or "gripper (type)"), how errors about a description built in code name it.
std::string describe(const GripperDescription& g);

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

}  // namespace fge::pipeline
