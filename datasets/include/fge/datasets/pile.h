#pragma once
// Piling by rigid-body physics (Bullet 3): parts dropped from random poses above the bin settle
// into a pile. One single-threaded Bullet world per pile, so a pile is a pure function of
// (config, part models, scene key): same inputs, bit-identical poses.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>

#include "fge/datasets/bin.h"
#include "fge/datasets/parts.h"
#include "fge/raycast_sensor/scene.h"

namespace fge::datasets {

struct PhysicsConfig {
  double time_step_s = 1.0 / 480.0;  // 240 Hz lets thin parts jitter and settle later
  int max_steps = 2000;           // per drop wave
  int settle_steps = 20;          // consecutive quiet steps that count as "at rest"
  double settle_linear_mm_s = 10.0;
  double settle_angular_rad_s = 0.5;
  double gravity_mm_s2 = 9810.0;
  double friction = 0.6;
  // Resistance to rolling (Bullet's rolling friction, a lever arm): without it cylinders and
  // tubes roll on the flat floor for many seconds.
  double rolling_friction_mm = 0.5;
  double restitution = 0.05;
  double linear_damping = 0.05;
  double angular_damping = 0.2;
  double collision_margin_mm = 0.2;  // Bullet's contact margin around every convex piece
  int max_drop_waves = 3;            // wave 1 drops all parts; later waves replace those that fell out

  void validate(const std::string& source) const;
};

struct PileConfig {
  BinConfig bin;
  std::vector<PartSpec> parts = {PartSpec{.kind = "nut"}};  // the part mix (by weight)
  int count = 20;                 // parts wanted in the bin
  double drop_height_mm = 20.0;   // lowest drop position above the bin's rim
  PhysicsConfig physics;

  void validate(const std::string& source) const;
};

// A part at rest in the pile.
struct PlacedPart {
  int model = 0;                 // index into the part models (dataset obj_id = model + 1)
  int drop_index = 0;            // which dropped part this was (drives its random stream)
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();  // part frame -> world (mm)
  float linear_speed_mm_s = 0;   // at the end of the simulation
  float angular_speed_rad_s = 0;
};

struct Pile {
  std::vector<PlacedPart> parts;
  int dropped = 0;        // parts dropped in all waves
  int fell_out = 0;       // parts removed because they ended outside the bin
  int steps = 0;          // simulation steps in all waves
  bool settled = false;   // the last wave came to rest before its step limit
};

// Piles `config.count` parts of `models` (chosen by config.parts[i].weight, model i built from
// config.parts[i]) into the bin. `scene_key` is derive_key(dataset seed, scene index).
Pile pile_parts(const PileConfig& config, const std::vector<Part>& models, std::uint64_t scene_key);

// The bin's id in the sensor's instance map (parts are 1, 2, ...; 0 is nothing at all).
constexpr int kBinInstanceId = 65535;

// The scene the sensor renders: meshes = [bin, models...], instances = [bin (kBinInstanceId),
// parts (instance_id 1, 2, ... in pile order)].
sensor::Scene make_scene(const BinConfig& bin, const std::vector<Part>& models, const Pile& pile);

nlohmann::json to_json(const PhysicsConfig& physics);
PhysicsConfig physics_from_json(const nlohmann::json& j, const std::string& source);
nlohmann::json to_json(const PileConfig& pile);
PileConfig pile_from_json(const nlohmann::json& j, const std::string& source);

}  // namespace fge::datasets
