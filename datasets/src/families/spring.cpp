// A helical compression spring of round wire: entangles with its neighbours, offers no flat face
// to a suction pad (the paper's Fig. 9 object b). Mesh: the wire swept along the helix; collision:
// a chain of capsules along the same helix, so another spring's wire can slip between the coils.

#include <cmath>
#include <numbers>

#include "../mesh_building.h"
#include "../part_family.h"

namespace fge::datasets::detail {
namespace {

constexpr int kMeshSamplesPerTurn = 24;
constexpr int kCapsulesPerTurn = 8;

// The helix's centre line, `per_turn` samples a turn, centred on the origin along z.
std::vector<Eigen::Vector3d> helix(double coil_radius, double pitch, double turns, int per_turn) {
  const int samples = std::max(2, static_cast<int>(std::ceil(turns * per_turn)) + 1);
  std::vector<Eigen::Vector3d> path;
  for (int i = 0; i < samples; ++i) {
    const double t = turns * i / (samples - 1);  // turns done
    const double a = 2.0 * std::numbers::pi * t;
    path.emplace_back(coil_radius * std::cos(a), coil_radius * std::sin(a), pitch * (t - turns / 2));
  }
  return path;
}

Part make_spring(const Dimensions& d) {
  const double r = d.at("wire_diameter") / 2, R = d.at("coil_diameter") / 2;
  const double pitch = d.at("pitch"), turns = d.at("turns");
  return wire_part("spring", helix(R, pitch, turns, kMeshSamplesPerTurn), helix(R, pitch, turns, kCapsulesPerTurn), r);
}

}  // namespace

PartFamily spring_family() {
  return {.kind = "spring",
          .defaults = {{"wire_diameter", 1.0}, {"coil_diameter", 8.0}, {"pitch", 3.0}, {"turns", 5.0}},
          .check =
              [](const Dimensions& d, double grow, double shrink, const std::string& source) {
                require(d.at("wire_diameter") * grow < d.at("pitch") * shrink, source,
                        "spring pitch must exceed wire_diameter (the coils would touch)");
                require(2 * d.at("wire_diameter") * grow < d.at("coil_diameter") * shrink, source,
                        "spring coil_diameter must exceed twice wire_diameter");
                require(d.at("turns") * shrink >= 1.0, source, "spring needs at least one turn");
              },
          .build = make_spring};
}

}  // namespace fge::datasets::detail
