#pragma once
// Piling by rigid-body physics (Bullet 3, through PhysicsWorld): parts dropped from random poses
// above the bin settle into a pile. One single-threaded world per pile, so a pile is a pure
// function of (config, part models, scene key): same inputs, bit-identical poses.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>

#include "fge/core/random.h"
#include "fge/datasets/bin.h"
#include "fge/datasets/parts.h"
#include "fge/datasets/physics.h"
#include "fge/raycast_sensor/scene.h"

namespace fge::datasets {

// The default parts box: 80 x 60 mm inside, 50 mm deep. Chosen by measurement (issue 8): 50 parts
// of the default mix pile three layers deep in it, about three quarters of them resting on other
// parts, median visib_fract about 0.77 (datasets/README.md "Default pile"). The 160 x 120 mm tote
// would need some 250 of these 10-30 mm parts for the same depth.
inline constexpr BinConfig kPartsBox{.inner_length_mm = 80.0, .inner_width_mm = 60.0, .wall_height_mm = 50.0};

struct PileConfig {
  BinConfig bin = kPartsBox;  // a "bin" object in JSON changes only the keys it names
  // The default is a real pile (issue 8): five kinds, the paper's Fig. 9 spring among them, several
  // layers deep in the default bin.
  std::vector<PartSpec> parts = {PartSpec{.kind = "nut"}, PartSpec{.kind = "washer"}, PartSpec{.kind = "bolt"},
                                 PartSpec{.kind = "l_bracket"}, PartSpec{.kind = "spring"}};  // the mix (by weight)
  int count = 50;                 // parts wanted in the bin (in the compartment)
  int compartment = 0;            // which compartment of the bin to fill (bin_region); 0 = the whole
                                  // inside when the bin has no dividers
  double drop_height_mm = 20.0;   // lowest drop position above the bin's rim
  PhysicsConfig physics;

  // Throws fge::Error naming `source` (a file, "config", a flag) and the key under `path`.
  void validate(const std::string& source, const std::string& path = "") const;
};

// A part at rest in the pile.
struct PlacedPart {
  int model = 0;                 // index into the part models (dataset obj_id = model + 1)
  int drop_index = 0;            // which dropped part this was (drives its random stream)
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();  // part frame -> world (mm)
  // Net speeds over the last at-rest window of the simulation (PhysicsWorld::net_linear_speed_mm_s):
  // what the at-rest rule bounds. Not the instantaneous velocity, which jitters for a part resting
  // in its contacts (clang's trajectories showed 0.96 rad/s on a part whose window turned less
  // than 0.5 rad/s).
  float linear_speed_mm_s = 0;
  float angular_speed_rad_s = 0;
};

// How much of a pile is a pile (issue 8's measures), from the parts at rest.
struct PileStats {
  // Parts stacked over the centre of the filled region: the median, over 25 vertical lines on a
  // 5 x 5 grid 4 mm apart around the centre, of how many parts' meshes each line passes through.
  double layers_at_centre = 0;
  // Share of the parts resting on other parts: those touched (collision shapes within 0.5 mm) by
  // another part at a point where that part's surface faces up (normal within 60 degrees of +z).
  double resting_on_parts = 0;
  int parts = 0;
};

struct Pile {
  std::vector<PlacedPart> parts;
  PileStats stats;
  int dropped = 0;        // parts dropped in all waves
  int fell_out = 0;       // parts removed because they ended outside the bin
  int steps = 0;          // simulation steps in all waves
  bool settled = false;   // the last wave came to rest before its step limit
};

// Piles `config.count` parts of `models` (chosen by config.parts[i].weight, model i built from
// config.parts[i]) into the bin. `scene_key` is derive_key(dataset seed, scene index).
// Drop schedule: batches of about one layer of the region (its area over the mix's mean footprint)
// are dropped from just above the rim or the pile (the highest part that is not falling), each part
// from a random pose, as low as its bounding sphere clears those dropped before it and the parts
// still falling; a batch falls (drop height plus two of the largest parts, plus 50 ms) before the
// next is dropped, then the pile settles; parts that ended
// outside the region are replaced in up to max_drop_waves waves. Throws fge::Error when the region
// is narrower than a part or when the count's bounding boxes would overfill it below the rim.
Pile pile_parts(const PileConfig& config, const std::vector<Part>& models, std::uint64_t scene_key);

// A pile after parts were taken out (a bin-clearing trial's pick): the parts of `parts` whose
// indices are not in `removed` are put into a fresh world at their poses, at rest, and stepped
// until the at-rest rule of PhysicsWorld::settle holds again (at most physics.max_steps). Returns them in their order
// (model and drop_index kept) with their new poses; parts that end outside the bin are dropped
// and counted in fell_out. Deterministic in its inputs. Throws fge::Error for a bad index.
Pile resettle_pile(const BinConfig& bin, const PhysicsConfig& physics, const std::vector<Part>& models,
                   const std::vector<PlacedPart>& parts, const std::vector<int>& removed);

// The statistics of `parts` at rest in the bin; `compartment` (-1 = whole inside) says whose centre.
PileStats pile_stats(const BinConfig& bin, const PhysicsConfig& physics, const std::vector<Part>& models,
                     const std::vector<PlacedPart>& parts, int compartment = -1);
nlohmann::json to_json(const PileStats& stats);

// All of the part's vertices lie inside the region (a compartment, or the whole inside for -1) and
// above the floor, up to a tolerance for contact margins.
bool part_inside_bin(const BinConfig& bin, const Part& part, const Eigen::Isometry3f& pose, int compartment = -1);

// An operator topping the bin up: `parts` (at rest) stay in a fresh world at their poses and new
// parts of the mix are dropped onto them, in waves as pile_parts drops them (drop indices after the
// existing ones, each part's randomness from derive_key(key, drop index)), until config.count parts
// rest in the bin. Existing parts keep their order, new ones follow. Deterministic in its inputs.
Pile refill_pile(const PileConfig& config, const std::vector<Part>& models, const std::vector<PlacedPart>& parts,
                 std::uint64_t key);

// A uniformly random rotation (Shoemake's method) from `rng`'s next three numbers.
Eigen::Quaterniond random_rotation(CounterRng& rng);

// The bin's id in the sensor's instance map (parts are 1, 2, ...; 0 is nothing at all).
constexpr int kBinInstanceId = 65535;

// The scene the sensor renders: meshes = [bin, models...], instances = [bin (kBinInstanceId),
// parts (instance_id 1, 2, ... in pile order)].
sensor::Scene make_scene(const BinConfig& bin, const std::vector<Part>& models, const Pile& pile);

nlohmann::json to_json(const PileConfig& pile);
PileConfig pile_from_json(const nlohmann::json& j, const std::string& source, const std::string& path = "");

}  // namespace fge::datasets
