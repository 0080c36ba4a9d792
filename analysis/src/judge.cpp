// The judge's entry points: ground truth from generated or stored scenes, pipeline grasps in the
// world frame, option checks, and the registry of judges by gripper type name.

#include "fge/analysis/judge.h"

#include <algorithm>
#include <cmath>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "judge_registry.h"

namespace fge::analysis {
namespace {

// `tolerance` on the rotation's orthonormality: 1e-6 for poses held in double; a pile's poses are
// floats composed from Bullet's body frames and principal axes, which drift by a few 1e-6 (an L
// bracket's did), so those get 1e-4, still far from any scaled or sheared transform.
bool finite_rigid(const Eigen::Isometry3d& pose, double tolerance = 1e-6) {
  const Eigen::Matrix3d& R = pose.linear();
  return pose.matrix().allFinite() && (R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < tolerance &&
         std::abs(R.determinant() - 1.0) < tolerance;
}

constexpr double kFloatPoseTolerance = 1e-4;

// The judges, one registration line each (the file that implements it defines the function).
struct Registration {
  const char* type;
  const Judge& (*judge)();
};
constexpr Registration kJudges[] = {
    {"two_finger", &two_finger_judge},
    {"vacuum", &vacuum_judge},
};

// Every option by its JSON name, for writing and reading alike.
template <class Options, class Visit>
void for_each_option(Options& o, Visit&& visit) {
  visit("lift_height_mm", o.lift_height_mm);
  visit("lift_speed_mm_s", o.lift_speed_mm_s);
  visit("lift_acceleration_mm_s2", o.lift_acceleration_mm_s2);
  visit("hold_time_s", o.hold_time_s);
  visit("time_step_s", o.time_step_s);
  visit("solver_iterations", o.solver_iterations);
  visit("lifted_share", o.lifted_share);
  visit("dynamic_radius_mm", o.dynamic_radius_mm);
  visit("grip_force_n", o.grip_force_n);
  visit("closing_speed_mm_s", o.closing_speed_mm_s);
  visit("finger_length_mm", o.finger_length_mm);
  visit("finger_mass_kg", o.finger_mass_kg);
  visit("finger_friction", o.finger_friction);
  visit("approach_tolerance_mm", o.approach_tolerance_mm);
  visit("vacuum_pressure_kpa", o.vacuum_pressure_kpa);
  visit("pad_friction", o.pad_friction);
  visit("seal_depth_tolerance_mm", o.seal_depth_tolerance_mm);
  visit("seal_normal_angle_deg", o.seal_normal_angle_deg);
  visit("pad_depth_error_mm", o.pad_depth_error_mm);
  visit("peel_angle_deg", o.peel_angle_deg);
  visit("peel_distance_mm", o.peel_distance_mm);
  visit("surface_sample_mm", o.surface_sample_mm);
  visit("empty_threshold", o.empty_threshold);
  visit("seal_bins", o.seal_bins);
  visit("seal_max_rise_mm", o.seal_max_rise_mm);
  visit("seal_ring_band_mm", o.seal_ring_band_mm);
  visit("analytic_friction", o.analytic_friction);
}

}  // namespace

nlohmann::json to_json(const JudgeOptions& options) {
  nlohmann::json j = nlohmann::json::object();
  for_each_option(options, [&](const char* name, const auto& value) { j[name] = value; });
  return j;
}

JudgeOptions judge_options_from_json(const nlohmann::json& j, const std::string& source) {
  JudgeOptions options;
  json::ObjectReader reader(j, source);
  for_each_option(options, [&](const char* name, auto& value) { reader.read(name, value); });
  reader.finish();
  options.validate(source);
  return options;
}

const char* to_string(Outcome outcome) {
  switch (outcome) {
    case Outcome::single_pick: return "single_pick";
    case Outcome::multiple_pick: return "multiple_pick";
    case Outcome::fail: return "fail";
    case Outcome::collision: return "collision";
  }
  return "unknown";
}

void GroundTruthScene::validate(const std::string& source) const {
  bin.validate(source + ".bin");
  physics.validate(source + ".physics");
  for (std::size_t i = 0; i < models.size(); ++i) {
    const datasets::Part& m = models[i];
    const std::string where = source + ".models[" + std::to_string(i) + "]";
    if (m.mesh.triangles.empty() || m.mesh.vertices.empty()) throw Error(where, "model has no mesh");
    if (m.convex_pieces.empty() && m.capsules.empty())
      throw Error(where, "model has no collision shape (no convex pieces, no capsules)");
    if (!(std::isfinite(m.material.density_kg_m3) && m.material.density_kg_m3 > 0 && m.material.density_kg_m3 < 1e5))
      throw Error(where, "material density must be in (0, 1e5) kg/m^3");
    for (const auto& v : m.mesh.vertices)
      if (!v.allFinite()) throw Error(where, "model mesh has a non-finite vertex");
    for (const auto& t : m.mesh.triangles)
      if ((t.array() < 0).any() || (t.array() >= static_cast<int>(m.mesh.vertices.size())).any())
        throw Error(where, "model mesh has a triangle with a vertex index out of range");
  }
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const datasets::PlacedPart& p = parts[i];
    const std::string where = source + ".parts[" + std::to_string(i) + "]";
    if (p.model < 0 || p.model >= static_cast<int>(models.size()))
      throw Error(where, "model index " + std::to_string(p.model) + " is not one of the " +
                             std::to_string(models.size()) + " models");
    if (!finite_rigid(p.pose.cast<double>(), kFloatPoseTolerance))
      throw Error(where, "pose is not a finite rigid transform");
  }
  camera.validate(source + ".camera");
  if (!finite_rigid(camera_pose)) throw Error(source + ".camera_pose", "is not a finite rigid transform");
}

GroundTruthScene ground_truth(const datasets::DatasetConfig& config, const std::vector<datasets::Part>& models,
                              const datasets::GeneratedScene& scene) {
  GroundTruthScene gt;
  gt.bin = config.pile.bin;
  gt.models = models;
  gt.parts = scene.pile.parts;
  gt.physics = config.pile.physics;
  // A rendered scene knows the camera it was seen with; a pile-only scene takes the configuration's.
  gt.camera = scene.frame.depth_mm.empty() ? config.sensor.camera : scene.frame.camera;
  gt.camera_pose = scene.frame.depth_mm.empty() ? config.sensor.camera_pose : scene.frame.camera_pose;
  gt.validate("scene " + std::to_string(scene.scene_index));
  return gt;
}

GroundTruthScene ground_truth(const datasets::Dataset& dataset, const datasets::DatasetScene& scene) {
  const datasets::DatasetConfig config = dataset.config();
  const std::string source = dataset.directory() + " scene " + std::to_string(scene.scene_index);
  GroundTruthScene gt;
  gt.bin = config.pile.bin;
  gt.models = datasets::make_models(config);
  gt.physics = config.pile.physics;
  gt.camera = scene.camera;
  gt.camera_pose = scene.world_to_camera.inverse();
  for (const datasets::GroundTruthPart& part : scene.parts) {
    if (part.obj_id < 1 || part.obj_id > static_cast<int>(gt.models.size()))
      throw Error(source, "ground truth names obj_id " + std::to_string(part.obj_id) + ", the configuration has " +
                              std::to_string(gt.models.size()) + " models");
    datasets::PlacedPart placed;
    placed.model = part.obj_id - 1;
    Eigen::Isometry3d world = gt.camera_pose * part.model_to_camera;
    // Stored rotations carry the rounding of their decimal text: re-orthonormalise.
    const Eigen::Quaterniond q(world.linear());
    world.linear() = q.normalized().toRotationMatrix();
    placed.pose = world.cast<float>();
    gt.parts.push_back(placed);
  }
  gt.validate(source);
  return gt;
}

GraspToJudge grasp_in_world(const pipeline::Grasp& grasp, const CameraIntrinsics& camera,
                            const Eigen::Isometry3d& camera_pose, const Image<std::uint16_t>& instance_id) {
  const std::string source = "grasp rank " + std::to_string(grasp.rank);
  camera.validate("camera");
  if (!finite_rigid(camera_pose)) throw Error("camera pose", "is not a finite rigid transform");
  if (!std::isfinite(grasp.theta) || !std::isfinite(grasp.depth_mm) || !std::isfinite(grasp.depth_below_surface_mm))
    throw Error(source, "theta, depth and depth below the surface must be finite");
  if (!(grasp.depth_mm > 0)) throw Error(source, "depth Z_s must be positive, got " + std::to_string(grasp.depth_mm));
  // The grasp point in the camera frame: the peak pixel at Z_s (eq. 15), then d_eff along the ray's
  // axis (eq. 6: the hand goes d below the surface along the approach axis, the optical axis).
  const double z = grasp.depth_mm;
  const Eigen::Vector3d surface((grasp.x - camera.cx) * z / camera.fx, (grasp.y - camera.cy) * z / camera.fy, z);
  const Eigen::Vector3d point = surface + Eigen::Vector3d(0, 0, grasp.depth_below_surface_mm);
  // Closing axis = the image direction of theta (from +x towards -y as displayed) = Rz(-theta)
  // in the camera frame (x right, y down, z forward); approach = +z of the camera.
  const Eigen::Matrix3d hand_in_camera = Eigen::AngleAxisd(-grasp.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  GraspToJudge out;
  out.hand_in_world.linear() = camera_pose.linear() * hand_in_camera;
  out.hand_in_world.translation() = camera_pose * point;
  if (!instance_id.empty()) {
    if (grasp.x < 0 || grasp.y < 0 || grasp.x >= instance_id.width() || grasp.y >= instance_id.height())
      throw Error(source, "pixel (" + std::to_string(grasp.x) + ", " + std::to_string(grasp.y) +
                              ") is outside the instance map");
    const int id = instance_id(grasp.x, grasp.y);
    out.target_instance = id == datasets::kBinInstanceId ? 0 : id;
  }
  return out;
}

void JudgeOptions::validate(const std::string& source) const {
  auto check = [&](bool ok, const char* field, const std::string& what) {
    if (!ok) throw Error(json::describe(source, field), what);
  };
  auto positive = [&](double v, const char* field, double max) {
    check(std::isfinite(v) && v > 0 && v <= max, field, "must be in (0, " + std::to_string(max) + "]");
  };
  positive(lift_height_mm, "lift_height_mm", 1000);
  positive(lift_speed_mm_s, "lift_speed_mm_s", 5000);
  positive(lift_acceleration_mm_s2, "lift_acceleration_mm_s2", 1e5);
  check(std::isfinite(hold_time_s) && hold_time_s >= 0 && hold_time_s <= 10, "hold_time_s", "must be in [0, 10] s");
  check(std::isfinite(time_step_s) && time_step_s >= 1e-5 && time_step_s <= 1.0 / 240, "time_step_s",
        "must be in [1e-5, 1/240] s");
  check(solver_iterations >= 1 && solver_iterations <= 1000, "solver_iterations", "must be in [1, 1000]");
  check(std::isfinite(lifted_share) && lifted_share > 0 && lifted_share < 1, "lifted_share", "must be in (0, 1)");
  positive(dynamic_radius_mm, "dynamic_radius_mm", 1e4);
  positive(grip_force_n, "grip_force_n", 1e4);
  positive(closing_speed_mm_s, "closing_speed_mm_s", 5000);
  positive(finger_length_mm, "finger_length_mm", 1000);
  positive(finger_mass_kg, "finger_mass_kg", 100);
  check(std::isfinite(finger_friction) && finger_friction >= 0 && finger_friction <= 10, "finger_friction",
        "must be in [0, 10]");
  check(std::isfinite(approach_tolerance_mm) && approach_tolerance_mm >= 0 && approach_tolerance_mm <= 5,
        "approach_tolerance_mm", "must be in [0, 5] mm");
  positive(vacuum_pressure_kpa, "vacuum_pressure_kpa", 101.325);
  check(std::isfinite(pad_friction) && pad_friction >= 0 && pad_friction <= 10, "pad_friction", "must be in [0, 10]");
  positive(seal_depth_tolerance_mm, "seal_depth_tolerance_mm", 50);
  check(std::isfinite(seal_normal_angle_deg) && seal_normal_angle_deg > 0 && seal_normal_angle_deg < 90,
        "seal_normal_angle_deg", "must be in (0, 90) degrees");
  positive(pad_depth_error_mm, "pad_depth_error_mm", 1000);
  check(std::isfinite(peel_angle_deg) && peel_angle_deg > 0 && peel_angle_deg < 90, "peel_angle_deg",
        "must be in (0, 90) degrees");
  positive(peel_distance_mm, "peel_distance_mm", 100);
  check(std::isfinite(surface_sample_mm) && surface_sample_mm >= 0.1 && surface_sample_mm <= 50, "surface_sample_mm",
        "must be in [0.1, 50] mm");
  check(empty_threshold >= 0 && empty_threshold <= 1000000, "empty_threshold", "must be in [0, 1e6]");
  check(seal_bins >= 3 && seal_bins <= 3600, "seal_bins", "must be in [3, 3600]");
  positive(seal_max_rise_mm, "seal_max_rise_mm", 100);
  positive(seal_ring_band_mm, "seal_ring_band_mm", 100);
  check(std::isfinite(analytic_friction) && analytic_friction > 0 && analytic_friction <= 10, "analytic_friction",
        "must be in (0, 10]");
}

const Judge& find_judge(std::string_view gripper_type) {
  for (const Registration& r : kJudges)
    if (gripper_type == r.type) return r.judge();
  std::string known;
  for (const Registration& r : kJudges) known += std::string(known.empty() ? "" : ", ") + r.type;
  throw Error("gripper type '" + std::string(gripper_type) + "'", "no judge for this gripper type (known: " + known + ")");
}

std::vector<std::string> judge_types() {
  std::vector<std::string> types;
  for (const Registration& r : kJudges) types.emplace_back(r.type);
  return types;
}

std::string gripper_type_name(const pipeline::GripperDescription& gripper) { return gripper.type; }

Judgement judge_grasp(const GroundTruthScene& scene, const pipeline::GripperDescription& gripper,
                      const GraspToJudge& grasp, const JudgeOptions& options) {
  return find_judge(gripper_type_name(gripper)).judge(scene, gripper, grasp, options);
}

}  // namespace fge::analysis
