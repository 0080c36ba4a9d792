// Trial configuration, units of work, shards, and the parallel run of units (trials.h).

#include "fge/analysis/trials.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/parallel.h"
#include "fge/core/random.h"
#include "fge/datasets/generate.h"
#include "trials_internal.h"

namespace fge::analysis {

namespace detail {

std::uint64_t name_hash(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : text) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

std::uint64_t pair_key(std::uint64_t seed, const std::string& family, const std::string& gripper_name) {
  return derive_key(seed, name_hash(family + "\n" + gripper_name));
}

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

Image<std::uint8_t> bin_workspace(const datasets::BinConfig& bin, const CameraIntrinsics& camera,
                                  const Eigen::Isometry3d& camera_pose) {
  const Rect inside = datasets::bin_image_region(bin, camera, camera_pose).inner_at_floor;
  if (inside.empty()) throw Error("bin", "the bin's inside is not in the camera's view");
  Image<std::uint8_t> mask(camera.width, camera.height, 0);
  for (int y = inside.y; y < inside.bottom(); ++y)
    for (int x = inside.x; x < inside.right(); ++x) mask(x, y) = 1;
  return mask;
}

RowContext make_row_context(const TrialConfig& config, int row, const datasets::Dataset* dataset) {
  const TrialRow& spec = config.rows.at(row);
  if (!config.dataset_dir.empty() && !dataset) throw Error(config.dataset_dir, "the dataset was not opened");
  RowContext ctx;
  ctx.scene = dataset ? dataset->config() : config.scene;
  if (!dataset) {
    ctx.scene.seed = config.seed;
    ctx.scene.pile.parts = spec.parts;
  }
  ctx.scene.validate(dataset ? dataset->directory() : std::string("scene"));
  ctx.models = datasets::make_models(ctx.scene);
  ctx.workspace = bin_workspace(ctx.scene.pile.bin, ctx.scene.sensor.camera, ctx.scene.sensor.camera_pose);
  ctx.key = pair_key(config.seed, spec.family, spec.gripper_name);
  return ctx;
}

GroundTruthScene ground_truth_of(const datasets::DatasetConfig& scene, const std::vector<datasets::Part>& models,
                                 const std::vector<datasets::PlacedPart>& parts, const CameraIntrinsics& camera,
                                 const Eigen::Isometry3d& camera_pose) {
  GroundTruthScene gt;
  gt.bin = scene.pile.bin;
  gt.models = models;
  gt.parts = parts;
  gt.physics = scene.pile.physics;
  gt.camera = camera;
  gt.camera_pose = camera_pose;
  return gt;
}

void record_grasp(AttemptRecord& record, const pipeline::Grasp& grasp) {
  record.x = grasp.x;
  record.y = grasp.y;
  record.theta = grasp.theta;
  record.score = grasp.score;
  record.depth_mm = grasp.depth_mm;
  record.depth_below_surface_mm = grasp.depth_below_surface_mm;
}

void record_judgement(AttemptRecord& record, const Judgement& judgement, const GroundTruthScene& scene) {
  record.outcome = to_string(judgement.outcome);
  record.reason = judgement.reason;
  record.target_model = judgement.target >= 0 ? scene.parts.at(judgement.target).model : -1;
  record.lifted = is_pick(judgement.outcome) ? static_cast<int>(judgement.lifted.size()) : 0;
  record.analytic = judgement.analytic;
}

}  // namespace detail

using namespace detail;

void GraspableOptions::validate(const std::string& source) const {
  auto check = [&](bool ok, const char* key, const std::string& what) {
    if (!ok) throw Error(source + "." + key, what);
  };
  check(drops >= 0 && drops <= 100000, "drops", "must be in [0, 100000]");
  check(std::isfinite(same_pose_deg) && same_pose_deg > 0 && same_pose_deg < 90, "same_pose_deg", "must be in (0, 90) degrees");
  check(std::isfinite(drop_height_mm) && drop_height_mm >= 0 && drop_height_mm <= 100, "drop_height_mm",
        "must be in [0, 100] mm");
  check(std::isfinite(grid_mm) && grid_mm > 0 && grid_mm <= 50, "grid_mm", "must be in (0, 50] mm");
  check(orientations >= 1 && orientations <= 360, "orientations", "must be in [1, 360]");
  check(max_judged >= 1 && max_judged <= 100000, "max_judged", "must be in [1, 100000]");
  check(std::isfinite(floor_clearance_mm) && floor_clearance_mm >= 0 && floor_clearance_mm <= 20,
        "floor_clearance_mm", "must be in [0, 20] mm");
}

void TrialConfig::validate() const {
  if (rows.empty()) throw Error("--gripper", "no rows to run (give a gripper and parts, or a dataset)");
  if (attempts < 1 || attempts > 10000000) throw Error("--attempts", "must be in [1, 10000000]");
  if (episode_attempts < 1) throw Error("--episode-attempts", "must be at least 1");
  if (refill_below < 0) throw Error("--refill-below", "must not be negative");
  if (refill_below > scene.pile.count)
    throw Error("--refill-below", "is " + std::to_string(refill_below) + ", more than the " +
                                      std::to_string(scene.pile.count) + " parts of a full bin");
  if (static_top < 1) throw Error("--top", "must be at least 1");
  if (!grasps_dir.empty() && dataset_dir.empty()) throw Error("--grasps", "needs --dataset (the scenes the grasps are for)");
  if (!grasps_dir.empty() && planner.name != "fge")
    throw Error("--grasps", "judges the grasps in the files; it does not run --planner " + planner.name);
  planner.validate();
  judge.validate("judge");
  graspable.validate("graspable");
  scene.validate("scene");
  std::set<std::string> names;
  for (const TrialRow& row : rows) {
    if (row.parts.empty()) throw Error("row " + row.family, "has no parts");
    pipeline::validate(row.pipeline);
    find_judge(gripper_type_name(row.gripper));  // a gripper type without a judge cannot be trialled
    const std::string name = row.family + " / " + row.gripper_name + " / " + row.variant;
    if (!names.insert(name).second) throw Error("rows", "\"" + name + "\" appears twice");
  }
}

nlohmann::json to_json(const TrialConfig& c) {
  nlohmann::json rows = nlohmann::json::array();
  for (const TrialRow& row : c.rows) {
    nlohmann::json parts = nlohmann::json::array();
    for (const auto& p : row.parts) parts.push_back(datasets::to_json(p));
    rows.push_back({{"family", row.family},
                    {"parts", parts},
                    {"gripper_name", row.gripper_name},
                    {"gripper", pipeline::to_json(row.gripper)},
                    {"variant", row.variant},
                    {"pipeline", pipeline::to_json(row.pipeline)}});
  }
  nlohmann::json scene = datasets::to_json(c.scene);
  scene["pile"].erase("parts");  // set per row
  const GraspableOptions& g = c.graspable;
  return {{"seed", c.seed},
          {"scene", scene},
          {"rows", rows},
          {"planner", {{"name", c.planner.name}, {"command", c.planner.command}}},
          {"judge", to_json(c.judge)},
          {"attempts", c.attempts},
          {"episode_attempts", c.episode_attempts},
          {"refill_below", c.refill_below},
          {"graspable",
           {{"drops", g.drops},
            {"same_pose_deg", g.same_pose_deg},
            {"drop_height_mm", g.drop_height_mm},
            {"grid_mm", g.grid_mm},
            {"orientations", g.orientations},
            {"max_judged", g.max_judged},
            {"floor_clearance_mm", g.floor_clearance_mm}}},
          {"dataset", c.dataset_dir},
          {"grasps", c.grasps_dir},
          {"static_top", c.static_top}};
}

std::vector<GraspableStudy> graspable_studies(const TrialConfig& config) {
  std::vector<GraspableStudy> studies;
  for (const TrialRow& row : config.rows) {
    const bool seen = std::any_of(studies.begin(), studies.end(), [&](const GraspableStudy& s) {
      return s.family == row.family && s.gripper_name == row.gripper_name;
    });
    if (!seen) studies.push_back({row.family, row.parts, row.gripper_name, row.gripper});
  }
  return studies;
}

int study_of_row(const TrialConfig& config, int row) {
  const auto studies = graspable_studies(config);
  for (int s = 0; s < static_cast<int>(studies.size()); ++s)
    if (studies[s].family == config.rows.at(row).family && studies[s].gripper_name == config.rows[row].gripper_name)
      return s;
  throw Error("row " + std::to_string(row), "has no graspable study");
}

std::vector<WorkUnit> work_units(const TrialConfig& config) {
  std::vector<WorkUnit> units;
  if (config.graspable.drops > 0) {
    const int studies = static_cast<int>(graspable_studies(config).size());
    for (int s = 0; s < studies; ++s) units.push_back({WorkUnit::Kind::graspable, 0, s, -1, 0, 0});
  }
  if (!config.grasps_dir.empty()) {
    // One unit per (row, scene); the scene count comes from the dataset's manifest.
    const int scenes = datasets::Dataset::open(config.dataset_dir, false).scene_count();
    for (int r = 0; r < static_cast<int>(config.rows.size()); ++r)
      for (int s = 0; s < scenes; ++s) units.push_back({WorkUnit::Kind::scene, 0, -1, r, s, config.static_top});
  } else {
    for (int r = 0; r < static_cast<int>(config.rows.size()); ++r)
      for (int e = 0, left = config.attempts; left > 0; ++e, left -= config.episode_attempts)
        units.push_back({WorkUnit::Kind::episode, 0, -1, r, e, std::min(left, config.episode_attempts)});
  }
  for (int i = 0; i < static_cast<int>(units.size()); ++i) units[i].index = i;
  return units;
}

std::vector<int> shard_units(int unit_count, Shard shard) {
  std::vector<int> units;
  for (int u = shard.index; u < unit_count; u += shard.count) units.push_back(u);
  return units;
}

int progress_steps(const TrialConfig& config, const std::vector<int>& indices) {
  const auto units = work_units(config);
  int steps = 0;
  for (int u : indices) {
    const WorkUnit& unit = units.at(u);
    steps += unit.kind == WorkUnit::Kind::graspable
                 ? config.graspable.drops * static_cast<int>(graspable_studies(config)[unit.study].parts.size())
                 : unit.attempts;
  }
  return steps;
}

std::vector<UnitResult> run_units(const TrialConfig& config, const std::vector<int>& indices, const RunOptions& options) {
  config.validate();
  const std::vector<WorkUnit> units = work_units(config);
  for (int u : indices)
    if (u < 0 || u >= static_cast<int>(units.size()))
      throw Error("unit " + std::to_string(u), "out of range (" + std::to_string(units.size()) + " units)");
  Progress progress(progress_steps(config, indices), options.progress);
  std::unique_ptr<datasets::Dataset> dataset;
  if (!config.dataset_dir.empty())
    dataset = std::make_unique<datasets::Dataset>(datasets::Dataset::open(config.dataset_dir));
  std::vector<RowContext> rows;
  for (int r = 0; r < static_cast<int>(config.rows.size()); ++r) rows.push_back(make_row_context(config, r, dataset.get()));
  Shared shared{config, std::move(rows), dataset.get(), progress, options.planner_factory};

  const int threads = std::min(resolve_threads(options.threads), std::max(1, static_cast<int>(indices.size())));
  std::vector<UnitResult> results(indices.size());
  parallel_for(static_cast<int>(indices.size()), threads, [&](int i, int w) {
    const WorkUnit& unit = units[indices[i]];
    const auto t0 = std::chrono::steady_clock::now();
    switch (unit.kind) {
      case WorkUnit::Kind::graspable: results[i] = run_graspable_study(shared, unit); break;
      case WorkUnit::Kind::episode: results[i] = run_episode(shared, unit, w); break;
      case WorkUnit::Kind::scene: results[i] = run_static_scene(shared, unit); break;
    }
    results[i].unit = unit;
    results[i].wall_ms = elapsed_ms(t0);
  });
  return results;
}

}  // namespace fge::analysis
