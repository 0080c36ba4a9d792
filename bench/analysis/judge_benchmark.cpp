// The judge's cost per grasp (issue 7): one judged grasp, two-finger and vacuum, on a generated
// pile of 30 parts (boxes, L brackets, cylinders, nuts: the 10 mm pad finds no grasp fge plans on
// a pile of only nuts, washers and bolts), against the baseline measured in the same run: the
// same gripper's clear grasp of a lone 30 x 16 x 16 mm steel box on the floor (the probe
// measured about 20 ms for "a 47 g box: grasp and lift 100 mm"). The ratio of the two is what
// the pile costs.
//
// The pile's grasp is fge's own: the pipeline plans on the scene's rendered frame (outside the
// timing), and the benchmark takes the best-ranked grasp that reaches physics (not a collision,
// not a failed seal), so the geometric stage and the simulated close / lift / hold are both in
// the figure. Counters: rank = which ranked grasp that is (0 = the best), outcome (0 single pick,
// 1 multiple, 2 fail, 3 collision), physics steps per judgement, parts in the scene, and the
// judge's dynamic radius (the pile benchmarks' argument: -1 = the default, 80 = the radius before
// session 2, for the ratio in the same run).
//
//   build/bench/analysis/fge_analysis_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <map>
#include <optional>
#include <string>

#include "fge/analysis/judge.h"
#include "fge/datasets/generate.h"
#include "fge/pipeline/gripper.h"
#include "fge/pipeline/pipeline.h"
#include "fge/raycast_sensor/sensor.h"

namespace {

namespace analysis = fge::analysis;
namespace datasets = fge::datasets;
namespace pipeline = fge::pipeline;

struct Case {
  pipeline::GripperDescription gripper;
  analysis::GroundTruthScene scene;
  analysis::GraspToJudge grasp;
  int rank = 0;
};

pipeline::GripperDescription gripper_named(const std::string& name) {
  return pipeline::load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/" + name + ".json");
}

// Straight down at `point`, closing along world y.
analysis::GraspToJudge top_down(const Eigen::Vector3d& point) {
  analysis::GraspToJudge g;
  const Eigen::Vector3d z(0, 0, -1), x(0, 1, 0);
  g.hand_in_world.linear().col(0) = x;
  g.hand_in_world.linear().col(1) = z.cross(x);
  g.hand_in_world.linear().col(2) = z;
  g.hand_in_world.translation() = point;
  return g;
}

Case lone_box(const std::string& gripper_name) {
  Case c;
  c.gripper = gripper_named(gripper_name);
  datasets::PartSpec spec{.kind = "box"};
  spec.dimensions = {{"x", 30.0}, {"y", 16.0}, {"z", 16.0}};
  c.scene.models.push_back(datasets::make_part(spec));
  datasets::PlacedPart p;
  p.pose = Eigen::Isometry3f::Identity();
  p.pose.translation() = Eigen::Vector3f(0, 0, 8);
  c.scene.parts.push_back(p);
  const fge::sensor::SensorConfig sensor;
  c.scene.camera = sensor.camera;
  c.scene.camera_pose = sensor.camera_pose;
  // Two-finger: fingertips at mid-height across the 16 mm side; vacuum: the pad on the top face.
  c.grasp = top_down({0, 0, c.gripper.type == "vacuum" ? 16.0 : 8.0});
  return c;
}

std::optional<Case> pile_of_30(const std::string& gripper_name) {
  datasets::DatasetConfig config;
  config.seed = 7;
  config.pile.parts = {{.kind = "box"}, {.kind = "l_bracket"}, {.kind = "cylinder"}, {.kind = "nut"}};
  config.pile.count = 30;
  config.sensor.threads = 1;
  const auto models = datasets::make_models(config);
  const datasets::GeneratedScene generated = datasets::generate_scene(config, models, 0);
  Case c;
  c.gripper = gripper_named(gripper_name);
  c.scene = analysis::ground_truth(config, models, generated);
  const fge::Rect inside =
      datasets::bin_image_region(config.pile.bin, generated.frame.camera, generated.frame.camera_pose).inner_at_floor;
  fge::Image<std::uint8_t> workspace(generated.frame.camera.width, generated.frame.camera.height, 0);
  for (int y = inside.y; y < inside.bottom(); ++y)
    for (int x = inside.x; x < inside.right(); ++x) workspace(x, y) = 1;
  pipeline::GraspPlanner planner(c.gripper, pipeline::PipelineConfig{});
  const pipeline::PipelineResult& result = planner.plan(generated.frame.depth_mm, generated.frame.camera, workspace);
  for (std::size_t r = 0; r < result.grasps.size(); ++r) {
    c.grasp = analysis::grasp_in_world(result.grasps[r], generated.frame.camera, generated.frame.camera_pose,
                                       generated.frame.instance_id);
    c.rank = static_cast<int>(r);
    if (analysis::judge_grasp(c.scene, c.gripper, c.grasp).steps > 0) return c;
  }
  return std::nullopt;
}

// Built once per (gripper, scene): generating and planning the pile is not what is measured.
const std::optional<Case>& case_for(const std::string& gripper_name, bool pile) {
  static std::map<std::pair<std::string, bool>, std::optional<Case>> cases;
  const auto key = std::make_pair(gripper_name, pile);
  auto it = cases.find(key);
  if (it == cases.end()) it = cases.emplace(key, pile ? pile_of_30(gripper_name) : lone_box(gripper_name)).first;
  return it->second;
}

// The pile benchmarks take JudgeOptions::dynamic_radius_mm as their argument (-1 = the default),
// so the default is timed against other radii in the same run; the _Iterations ones take
// JudgeOptions::solver_iterations instead.
void run(benchmark::State& state, const std::string& gripper_name, bool pile, bool iterations_arg = false) {
  const std::optional<Case>& c = case_for(gripper_name, pile);
  if (!c) {
    state.SkipWithError("no grasp of fge's on the pile reaches physics");
    return;
  }
  analysis::JudgeOptions options;
  if (iterations_arg) options.solver_iterations = int(state.range(0));
  else if (pile && state.range(0) >= 0) options.dynamic_radius_mm = double(state.range(0));
  state.counters["solver_iterations"] = options.solver_iterations;
  state.counters["dynamic_radius_mm"] = options.dynamic_radius_mm;
  long long steps = 0;
  analysis::Outcome outcome = analysis::Outcome::fail;
  for (auto _ : state) {
    const analysis::Judgement j = analysis::judge_grasp(c->scene, c->gripper, c->grasp, options);
    steps += j.steps;
    outcome = j.outcome;
    benchmark::DoNotOptimize(j.parts_after.data());
  }
  state.SetItemsProcessed(state.iterations());  // items = judged grasps
  state.counters["parts"] = double(c->scene.parts.size());
  state.counters["rank"] = c->rank;
  state.counters["outcome"] = static_cast<int>(outcome);
  state.counters["steps"] = double(steps) / double(state.iterations());
}

void BM_JudgeTwoFinger_LoneBox(benchmark::State& state) { run(state, "two_finger", false); }
void BM_JudgeTwoFinger_Pile30(benchmark::State& state) { run(state, "two_finger", true); }
void BM_JudgeTwoFinger_Pile30_Iterations(benchmark::State& state) { run(state, "two_finger", true, true); }
void BM_JudgeVacuum_LoneBox(benchmark::State& state) { run(state, "vacuum", false); }
void BM_JudgeVacuum_Pile30_Iterations(benchmark::State& state) { run(state, "vacuum", true, true); }
void BM_JudgeVacuum_Pile30(benchmark::State& state) { run(state, "vacuum", true); }
BENCHMARK(BM_JudgeTwoFinger_LoneBox)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_JudgeTwoFinger_Pile30)->Unit(benchmark::kMillisecond)->UseRealTime()->Arg(-1)->Arg(80)->Arg(40)->Arg(20);
BENCHMARK(BM_JudgeTwoFinger_Pile30_Iterations)->Unit(benchmark::kMillisecond)->UseRealTime()->Arg(20)->Arg(100);
BENCHMARK(BM_JudgeVacuum_LoneBox)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_JudgeVacuum_Pile30)->Unit(benchmark::kMillisecond)->UseRealTime()->Arg(-1)->Arg(80)->Arg(40)->Arg(20);
BENCHMARK(BM_JudgeVacuum_Pile30_Iterations)->Unit(benchmark::kMillisecond)->UseRealTime()->Arg(20)->Arg(100);

}  // namespace

BENCHMARK_MAIN();
