// An S-hook bent from round wire: a straight shank with a half-turn bend at each end, curling to
// opposite sides, each ending in a short straight tip. Hooks catch each other and the other parts
// (the paper's Fig. 9 object c, "complex shape ... easily entangled"). Mesh: the wire swept along
// the centre line; collision: a chain of capsules along a coarser sampling of the same line.
// Part frame: the shank on the z axis, the bends in the xz plane, centred on the bends' extent.

#include <cmath>
#include <numbers>

#include "../mesh_building.h"
#include "../part_family.h"

namespace fge::datasets::detail {
namespace {

constexpr int kMeshSamplesPerBend = 16;
constexpr int kCapsulesPerBend = 6;

// Bottom tip -> bottom bend -> shank -> top bend -> top tip, `per_bend` segments per half turn.
std::vector<Eigen::Vector3d> s_hook(double length, double bend_radius, double tip, int per_bend) {
  const double R = bend_radius, zb = -length / 2 + R, zt = length / 2 - R;
  std::vector<Eigen::Vector3d> path;
  path.emplace_back(-2 * R, 0, zb + tip);
  for (int i = 0; i <= per_bend; ++i) {  // under the bottom: from (-2R, zb) to (0, zb)
    const double a = std::numbers::pi + std::numbers::pi * i / per_bend;
    path.emplace_back(-R + R * std::cos(a), 0, zb + R * std::sin(a));
  }
  for (int i = 0; i <= per_bend; ++i) {  // over the top: from (0, zt) to (2R, zt)
    const double a = std::numbers::pi - std::numbers::pi * i / per_bend;
    path.emplace_back(R + R * std::cos(a), 0, zt + R * std::sin(a));
  }
  path.emplace_back(2 * R, 0, zt - tip);
  return path;
}

Part make_hook(const Dimensions& d) {
  const double r = d.at("wire_diameter") / 2, R = d.at("bend_diameter") / 2;
  const double length = d.at("length"), tip = d.at("tip_length");
  return wire_part("hook", s_hook(length, R, tip, kMeshSamplesPerBend), s_hook(length, R, tip, kCapsulesPerBend), r);
}

}  // namespace

PartFamily hook_family() {
  return {.kind = "hook",
          .defaults = {{"wire_diameter", 2.0}, {"length", 40.0}, {"bend_diameter", 12.0}, {"tip_length", 5.0}},
          .check =
              [](const Dimensions& d, double grow, double shrink, const std::string& source) {
                // The hook's mouth (bend diameter less one wire) must let another wire in.
                require(2 * d.at("wire_diameter") * grow < d.at("bend_diameter") * shrink, source,
                        "hook bend_diameter must exceed twice wire_diameter");
                require(d.at("bend_diameter") * grow + d.at("wire_diameter") * grow < d.at("length") * shrink, source,
                        "hook length must exceed bend_diameter plus wire_diameter (no room for a shank)");
              },
          .build = make_hook};
}

}  // namespace fge::datasets::detail
