#pragma once
// The tote parts are piled into: a floor and four walls.
// World frame (shared with the pile and the camera): z up, the top of the floor at z = 0, the
// bin centred on the origin with its length along x.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "fge/raycast_sensor/scene.h"

namespace fge::datasets {

// A tote. (The default pile, pile.h, fills a smaller, deeper-filled parts box of its own.)
struct BinConfig {
  double inner_length_mm = 160.0;  // along x
  double inner_width_mm = 120.0;   // along y
  double wall_height_mm = 50.0;    // above the floor's top
  double wall_thickness_mm = 5.0;
  double floor_thickness_mm = 5.0;
  // Dividers (full wall height) split the inside into compartments_x x compartments_y compartments,
  // as in the paper's parts box (Fig. 8).
  int compartments_x = 1;
  int compartments_y = 1;
  double divider_thickness_mm = 3.0;

  // Throws fge::Error naming `source` (a file, "config", a flag) and the key under `path`.
  void validate(const std::string& source, const std::string& path = "") const;
};

// An axis-aligned box of the bin (world frame, mm).
struct BinBox {
  Eigen::Vector3d centre;
  Eigen::Vector3d half_extents;
};

// Floor, two long walls (full outer length), two short walls (between them), then the dividers:
// disjoint boxes.
std::vector<BinBox> bin_boxes(const BinConfig& bin);

// The inner rectangle of compartment `index` (iy * compartments_x + ix, ix along x), or of the
// whole inside for -1 (world xy, mm). Throws fge::Error for an index out of range.
struct BinRegion {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double length() const { return x1 - x0; }
  double width() const { return y1 - y0; }
  Eigen::Vector2d centre() const { return {0.5 * (x0 + x1), 0.5 * (y0 + y1)}; }
};
BinRegion bin_region(const BinConfig& bin, int compartment = -1);
int compartment_count(const BinConfig& bin);
// The same boxes as one mesh of closed, outward-oriented boxes.
sensor::TriangleMesh make_bin_mesh(const BinConfig& bin);

// True when `p` (world, mm) lies inside the bin's inner space, up to `height_above_rim_mm` above the rim.
bool inside_bin(const BinConfig& bin, const Eigen::Vector3d& p, double height_above_rim_mm);

nlohmann::json to_json(const BinConfig& bin);
// Strict (fge/core/json.h): unknown keys and wrong types are errors naming `source` (the file) and
// the key under `path` (the object's key path in it). The same holds for every *_from_json below.
// Missing keys keep the values of `base`.
BinConfig bin_from_json(const nlohmann::json& j, const std::string& source, const std::string& path = "",
                        const BinConfig& base = {});

}  // namespace fge::datasets
