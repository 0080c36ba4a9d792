// Each pipeline stage and the whole pipeline at 640x480, N = 8, K = 9, for the two-finger and
// the vacuum gripper, with every registered kernel (issue 2 and 3). The scene is the built-in
// synthetic one. Run: build/bench/pipeline/fge_pipeline_bench --benchmark_format=json
// BM_*Reused and BM_Planner measure the steady state of many frames (prepared objects and
// buffers reused: GraspPlanner); BM_HeightMap, BM_Segmentation and BM_Pipeline the one-shot calls.
// The paper: 0.31 s (two-finger) and 0.17 s (vacuum) on a 2 GHz Core2 Duo.

#include <benchmark/benchmark.h>

#include <string>

#include "fge/kernels/registry.h"
#include "fge/pipeline/pipeline.h"
#include "fge/pipeline/synthetic_scene.h"

namespace {

using namespace fge;
using namespace fge::pipeline;

struct Fixture {
  SyntheticScene scene = builtin_scene();
  Image<float> depth = render_depth(scene);
  GripperDescription two_finger = load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/two_finger.json");
  GripperDescription vacuum = load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/vacuum.json");
  PipelineConfig config;  // defaults: N = 8, K = 9
  HeightMap map = make_height_map(depth, config.height_map);
  double pitch = median_valid_depth(depth) / scene.camera.fx;
  Segmentation segmentation = segment(map, config.segmentation, {}, pitch);

  const GripperDescription& gripper(int which) const { return which == 0 ? two_finger : vacuum; }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void set_labels(benchmark::State& state, const std::string& kernel, int which) {
  state.SetLabel(kernel + (which == 0 ? "/two_finger" : "/vacuum"));
}

void BM_HeightMap(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(make_height_map(f.depth, f.config.height_map));
  state.SetItemsProcessed(state.iterations() * f.depth.width() * f.depth.height());
}
BENCHMARK(BM_HeightMap)->Unit(benchmark::kMillisecond);

void BM_Segmentation(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(segment(f.map, f.config.segmentation, {}, f.pitch));
  state.SetItemsProcessed(state.iterations() * f.depth.width() * f.depth.height());
}
BENCHMARK(BM_Segmentation)->Unit(benchmark::kMillisecond);

// The same stages writing into buffers kept from the previous frame (as GraspPlanner runs them).
void BM_HeightMapReused(benchmark::State& state) {
  const Fixture& f = fixture();
  HeightMap map;
  HeightMapScratch scratch;
  for (auto _ : state) {
    make_height_map(f.depth, f.config.height_map, map, scratch);
    benchmark::DoNotOptimize(map.valid_count);
  }
  state.SetItemsProcessed(state.iterations() * f.depth.width() * f.depth.height());
}
BENCHMARK(BM_HeightMapReused)->Unit(benchmark::kMillisecond);

void BM_SegmentationReused(benchmark::State& state) {
  const Fixture& f = fixture();
  Segmentation seg;
  SegmentationScratch scratch;
  for (auto _ : state) {
    segment(f.map, f.config.segmentation, {}, f.pitch, seg, scratch);
    benchmark::DoNotOptimize(seg.candidates.data());
  }
  state.SetItemsProcessed(state.iterations() * f.depth.width() * f.depth.height());
}
BENCHMARK(BM_SegmentationReused)->Unit(benchmark::kMillisecond);

void BM_GripperModel(benchmark::State& state) {
  const Fixture& f = fixture();
  const int which = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(build_gripper_model(f.gripper(which), f.pitch, 8));
  set_labels(state, "-", which);
}
BENCHMARK(BM_GripperModel)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Thresholds + counts + graspability + peaks for all candidates, kernels prepared beforehand.
void BM_Graspability(benchmark::State& state, std::string kernel) {
  const Fixture& f = fixture();
  const int which = static_cast<int>(state.range(0));
  GraspabilityConfig config = f.config.graspability;
  config.kernel = kernel;
  config.keep_maps = false;
  const GripperModel model = build_gripper_model(f.gripper(which), f.pitch, config.orientations);
  GraspabilityEvaluator evaluator(model, f.depth.size(), config);
  std::vector<CandidateGrasp> results;
  for (auto _ : state) {
    evaluator.evaluate(f.map, f.segmentation, results);
    benchmark::DoNotOptimize(results.data());
  }
  set_labels(state, kernel, which);
  state.counters["candidates"] = static_cast<double>(f.segmentation.candidates.size());
}

// Everything from depth to ranked grasps with poses, as `fge grasp` runs it (minus file I/O).
void BM_Pipeline(benchmark::State& state, std::string kernel) {
  const Fixture& f = fixture();
  const int which = static_cast<int>(state.range(0));
  PipelineConfig config = f.config;
  config.graspability.kernel = kernel;
  config.graspability.keep_maps = false;
  for (auto _ : state) benchmark::DoNotOptimize(run_pipeline(f.depth, f.scene.camera, f.gripper(which), config));
  set_labels(state, kernel, which);
}

// The steady state of many frames: one GraspPlanner (model, kernels, buffers) reused; the pitch
// is the same every frame here, so nothing is rebuilt.
void BM_Planner(benchmark::State& state, std::string kernel) {
  const Fixture& f = fixture();
  const int which = static_cast<int>(state.range(0));
  PipelineConfig config = f.config;
  config.graspability.kernel = kernel;
  config.graspability.keep_maps = false;
  GraspPlanner planner(f.gripper(which), config);
  planner.plan(f.depth, f.scene.camera);  // the first frame prepares everything
  for (auto _ : state) benchmark::DoNotOptimize(planner.plan(f.depth, f.scene.camera).grasps.data());
  set_labels(state, kernel, which);
}

const int registered = [] {
  for (const std::string& name : kernels::kernel_names()) {
    // naive takes about a second a frame: two iterations are enough to see it.
    auto* g = benchmark::RegisterBenchmark(("BM_Graspability/" + name).c_str(), BM_Graspability, name);
    auto* p = benchmark::RegisterBenchmark(("BM_Pipeline/" + name).c_str(), BM_Pipeline, name);
    auto* q = benchmark::RegisterBenchmark(("BM_Planner/" + name).c_str(), BM_Planner, name);
    for (auto* b : {g, p, q}) {
      b->ArgName("gripper")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
      if (name == "naive") b->Iterations(2);
    }
  }
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
