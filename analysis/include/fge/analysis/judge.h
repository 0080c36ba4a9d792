#pragma once
// The judge (issue 7, ALGORITHM.md section 7): is a grasp good, on a scene whose ground truth a
// simulation knows (every part's mesh, pose and mass, the bin)? One judge per gripper type, found
// by the gripper's type name; each runs a geometric check on the real meshes, then rigid-body
// physics (Bullet), and scores the grasp with the analytic metrics of GraspNet-1Billion (force
// closure) and SuctionNet-1Billion (seal, wrench) beside the physics outcome.
//
//   two_finger: the open fingers (boxes from the gripper description) swept along the approach
//               axis from above everything down to the grasp depth must touch no part and no bin
//               wall; then the fingers close with a bounded force (a velocity motor capped at the
//               grip force, the second finger a servo mirroring the first), the hand lifts and
//               holds; single pick / multiple pick / fail (slipped, fell, twisted out) / collision.
//   vacuum:     the pad's disk at the grasp pose must seal on one face of one part (sample points
//               all on the same part, within a depth tolerance, normals within an angle of the pad
//               axis); then suction holds with force and torque limits from pad area and vacuum
//               pressure while the hand lifts, so a heavy part picked far from its centre of mass
//               peels off.
//
// World frame: z up, the floor's top at z = 0, millimetres (datasets/bin.h). Every function is
// deterministic: the same scene, gripper, grasp and options give the same Judgement bit for bit
// (one single-threaded Bullet world per call). Library code: no files, no output, fge::Error for
// bad input.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>

#include "fge/core/camera.h"
#include "fge/core/image.h"
#include "fge/datasets/bin.h"
#include "fge/datasets/config.h"
#include "fge/datasets/dataset.h"
#include "fge/datasets/generate.h"
#include "fge/datasets/parts.h"
#include "fge/datasets/pile.h"
#include "fge/pipeline/gripper.h"
#include "fge/pipeline/pipeline.h"

namespace fge::analysis {

// What a simulation knows about one scene: what a grasp is judged against.
struct GroundTruthScene {
  datasets::BinConfig bin;
  std::vector<datasets::Part> models;       // meshes (mm), convex pieces (collision shapes), material
  std::vector<datasets::PlacedPart> parts;  // the parts in the bin, world poses (mm); instance id = index + 1
  datasets::PhysicsConfig physics;          // friction, restitution, damping, margins of the pile
  CameraIntrinsics camera;                  // the camera the planner saw the pile with
  Eigen::Isometry3d camera_pose = Eigen::Isometry3d::Identity();  // camera frame -> world (mm)

  // Throws fge::Error naming `source` for a part whose model index is out of range, a non-finite
  // pose, a model without mesh or convex pieces, or a model whose material density is not positive.
  void validate(const std::string& source) const;
};

// From a generated scene (datasets::generate_scene with `config` and `models`, the same ones).
GroundTruthScene ground_truth(const datasets::DatasetConfig& config, const std::vector<datasets::Part>& models,
                              const datasets::GeneratedScene& scene);
// From a scene of a dataset on disk: the models are rebuilt from the dataset's configuration
// (make_models is deterministic), the world poses come from the scene's ground truth and camera
// pose. Throws fge::Error when a ground-truth part names a model the configuration does not have.
GroundTruthScene ground_truth(const datasets::Dataset& dataset, const datasets::DatasetScene& scene);

// A grasp in the world frame.
struct GraspToJudge {
  // Gripper frame -> world (mm). +z = approach direction (down into the pile), +x = closing
  // direction, +y = z x x; origin = the grasp point (two-finger: the centre between the fingertips
  // at grasp depth; vacuum: the pad centre on the surface).
  Eigen::Isometry3d hand_in_world = Eigen::Isometry3d::Identity();
  int target_instance = 0;  // instance id the planner aimed at (scene.parts[id - 1]; 0 = unknown)
};

// From a ranked pipeline grasp (pixel, theta, Z_s, d_eff) seen by `camera` at `camera_pose`:
// the peak pixel back-projected at Z_s, moved d_eff further along the optical axis; the approach
// axis is the optical axis, the closing axis the image direction of theta (pipeline/pose.h, with
// the exact calibration a simulation has: sensor frame -> world = camera_pose). With an instance
// map (the frame's ground truth), target_instance is the part seen at the peak pixel (0 when the
// pixel shows the bin or nothing). Throws fge::Error for a non-finite grasp or camera.
GraspToJudge grasp_in_world(const pipeline::Grasp& grasp, const CameraIntrinsics& camera,
                            const Eigen::Isometry3d& camera_pose, const Image<std::uint16_t>& instance_id = {});

enum class Outcome { single_pick, multiple_pick, fail, collision };
const char* to_string(Outcome outcome);

// GraspNet-1Billion / SuctionNet-1Billion style scores (analysis/README.md gives the definitions
// and how ours differ). Missing = not computed for this gripper type.
struct AnalyticScores {
  // two-finger: the smallest friction coefficient in {0.2, 0.4, ..., 1.2} at which the two
  // contacts on the closing line are in force closure; nullopt: none (or no two contacts).
  std::optional<double> force_closure_mu;
  // two-finger: the antipodal angle behind it: the larger of the two angles between a contact's
  // inward normal and the line to the other contact (degrees); force closure at mu iff
  // tan(angle) <= mu. nullopt: fewer than two contacts on the closing line.
  std::optional<double> antipodal_angle_deg;
  // two-finger: fewer than JudgeOptions::empty_threshold surface points in the closing region.
  bool empty_closing_region = false;
  int closing_region_points = 0;
  // vacuum: SuctionNet's seal score in [0, 1] (0 = no seal: an empty angular bin of the contact
  // ring, or a point rising more than 5 mm above the contact plane inside the ring).
  std::optional<double> seal_score;
  // vacuum: SuctionNet's wrench score in [0, 1]: 1 - min(1, gravity torque about the cup / the
  // cup's resistance to it).
  std::optional<double> wrench_score;
  // Whether the analytic scores call this grasp good: two-finger: not empty and force closure at
  // JudgeOptions::analytic_friction; vacuum: seal > 0 and wrench > 0. For agreement statistics
  // against the physics outcome (a pick = single or multiple).
  bool analytic_success = false;
};

// How the held target moved relative to the hand between the end of closing (or attachment) and
// the end of the hold: "twisted" and "slipped" measured, so two grasps can be compared.
struct HoldMotion {
  double twist_deg = 0;  // largest rotation of the target relative to the hand during lift and hold
  double slip_mm = 0;    // largest displacement of the target's centre of mass relative to the hand
};

struct Judgement {
  Outcome outcome = Outcome::fail;
  std::string reason;          // one line, e.g. "finger 2 hits part 7 during the approach"
  int target = -1;             // index into scene.parts the grasp was judged on (-1: none found)
  std::vector<int> lifted;     // indices into scene.parts held after the lift, ascending
  // Every part's pose after the trial (the pile as physics left it; lifted parts where the hand
  // holds them); the scene's own poses when the grasp never reached physics (collision, no seal).
  std::vector<Eigen::Isometry3f> parts_after;
  AnalyticScores analytic;
  HoldMotion hold;
  double sim_time_s = 0;       // simulated seconds
  int steps = 0;               // physics steps
};

struct JudgeOptions {
  // Motion (both types).
  double lift_height_mm = 100.0;
  double lift_speed_mm_s = 300.0;
  double lift_acceleration_mm_s2 = 3000.0;
  double hold_time_s = 0.3;               // at the top, before the held parts are counted
  double time_step_s = 1.0 / 1000.0;      // 1 kHz: at 240 Hz fingers pass through a 3 mm bar
  // 100, not the probe's 20: with 20 the 50 g fingers close through a 1 g, 1 mm strip or a 2 mm
  // wire hook ("closed on nothing" with both fingers on it); 50 still fails a strip on its edge
  // (judge_scenes_test, Light_thin_strip...; measured in the trials: analysis/README.md).
  int solver_iterations = 100;
  // A part counts as lifted when its centre of mass ends this share of the lift height higher.
  double lifted_share = 0.5;
  // Parts further than this from the grasp point (bounding sphere) stay fixed in the physics
  // world: a lift does not disturb them, and the trial stays cheap in a full bin. 20 mm covers
  // what the shipped fingers reach (12 + 5 mm from the centre); 80 (before session 2) woke
  // nearly the whole bin for the same verdicts (analysis/README.md, "Judge speed").
  double dynamic_radius_mm = 20.0;

  // Two-finger.
  double grip_force_n = 20.0;             // the cap of the closing motor (per finger)
  double closing_speed_mm_s = 100.0;
  double finger_length_mm = 40.0;         // fingertip to palm
  double finger_mass_kg = 0.05;
  // Bullet multiplies two bodies' friction values: part-finger mu = physics.friction * this.
  double finger_friction = 1.0;
  double approach_tolerance_mm = 0.01;    // penetration below this is touching, not colliding

  // Vacuum.
  double vacuum_pressure_kpa = 60.0;      // pressure difference across the pad
  double pad_friction = 0.8;              // pad-part friction (lateral and torsional limits)
  double seal_depth_tolerance_mm = 2.0;   // the pad's compliance: surface points within this of the first contact
  double seal_normal_angle_deg = 30.0;    // surface normals within this of the pad axis
  double pad_depth_error_mm = 5.0;        // planned pad depth further than this from the surface: fail
  double peel_angle_deg = 10.0;           // relative rotation that breaks the seal
  double peel_distance_mm = 2.0;          // relative displacement that breaks the seal

  // Analytic metrics.
  double surface_sample_mm = 2.0;         // surface point spacing for the closing-region count
  int empty_threshold = 10;               // GraspNet: fewer points = empty grasp
  int seal_bins = 72;                     // SuctionNet: angular bins of the contact ring
  double seal_max_rise_mm = 5.0;          // SuctionNet: a point higher than this above the contact plane fails
  double seal_ring_band_mm = 1.0;         // SuctionNet: ring points within this of the pad radius
  double analytic_friction = 0.6;         // force closure at this mu counts as an analytic success

  // Throws fge::Error naming `source` and the field for a non-finite or out-of-range value.
  void validate(const std::string& source) const;
};

// {"lift_height_mm": 100, ...}: every field above by its name. Reading: every key optional
// (defaults above), unknown keys and bad values are fge::Errors naming `source` and the key.
nlohmann::json to_json(const JudgeOptions& options);
JudgeOptions judge_options_from_json(const nlohmann::json& j, const std::string& source);

// One judge per gripper type (the gripper registry's type names: "two_finger", "vacuum").
class Judge {
 public:
  virtual ~Judge() = default;
  virtual std::string_view gripper_type() const = 0;
  // Throws fge::Error for bad input: a scene that fails validate(), an empty scene, a gripper of
  // another type or with nonsense dimensions, a non-finite or non-rigid pose, a target instance
  // that is not a part, options that fail validate().
  virtual Judgement judge(const GroundTruthScene& scene, const pipeline::GripperDescription& gripper,
                          const GraspToJudge& grasp, const JudgeOptions& options = {}) const = 0;
};

// The judge for a gripper type name; fge::Error listing the known types otherwise.
const Judge& find_judge(std::string_view gripper_type);
std::vector<std::string> judge_types();
// The gripper's type name, as find_judge takes it.
std::string gripper_type_name(const pipeline::GripperDescription& gripper);
// find_judge(gripper_type_name(gripper)).judge(...).
Judgement judge_grasp(const GroundTruthScene& scene, const pipeline::GripperDescription& gripper,
                      const GraspToJudge& grasp, const JudgeOptions& options = {});

// As JSON for output files. Analytic scores not computed are null. A judgement: outcome, reason,
// target_instance (0 = none), lifted_instances (instance ids, ascending), analytic, hold,
// sim_time_s, steps; parts_after is left out.
nlohmann::json to_json(const AnalyticScores& scores);
nlohmann::json to_json(const Judgement& judgement);

// For agreement statistics: a pick is a single or multiple pick.
inline bool is_pick(Outcome o) { return o == Outcome::single_pick || o == Outcome::multiple_pick; }

}  // namespace fge::analysis
