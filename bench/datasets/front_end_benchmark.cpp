// Issue 11's figures in one run:
//  - BM_FrontEnd{Fixed,Auto}: the front end on a 640x480 generated bin frame, the old path (height
//    map from the reference depth, fixed tolerances, whole frame) against the new one (noise
//    estimate, container search and inside, heights from the floor plane, auto tolerances). The
//    difference of the medians is the time the new front end adds.
//  - BM_Planner{Fixed,Auto}: the same two front ends inside the whole pipeline (GraspPlanner).
//  - BM_SegmentationQuality/<noise %>/<parts>/<tau in 0.1 mm, 0 = auto>: purity and recall (counters) of the default
//    pipeline's candidates (K = 30) against the instance map, the sensor's noise model scaled
//    0.5x-4x, piles of 10, 20 and 30 parts; wall_grasps counts grasps on a bin wall or rim.
//    Each iteration is another scene (seeds 1, 2, ...); counters are means over iterations.

#include <benchmark/benchmark.h>

#include <string>

#include "fge/analysis/segmentation_quality.h"
#include "fge/datasets/generate.h"
#include "fge/pipeline/pipeline.h"

namespace {

using namespace fge;

datasets::DatasetConfig pile_config(int count, double noise_scale, std::uint64_t seed) {
  datasets::DatasetConfig config;
  config.seed = seed;
  config.pile.count = count;
  config.pile.parts = {{.kind = "box"}, {.kind = "nut"}, {.kind = "l_bracket"}, {.kind = "cylinder"}};
  config.sensor.noise.decoding_sigma_px *= noise_scale;
  config.sensor.threads = 1;
  return config;
}

const datasets::GeneratedScene& timing_scene() {
  static const datasets::GeneratedScene scene = datasets::generate_scene(pile_config(20, 1.0, 5), 0);
  return scene;
}

void BM_FrontEndFixed(benchmark::State& state) {
  const sensor::Frame& f = timing_scene().frame;
  pipeline::PipelineConfig config;
  config.segmentation.edge_threshold_mm = 2.0;
  config.segmentation.plane_rms_tolerance_mm = 0.5;
  pipeline::HeightMap map;
  pipeline::HeightMapScratch hs;
  pipeline::Segmentation seg;
  pipeline::SegmentationScratch ss;
  const double pitch = 350.0 / f.camera.fx;
  for (auto _ : state) {
    pipeline::make_height_map(f.depth_mm, config.height_map, map, hs);
    pipeline::segment(map, config.segmentation, {}, pitch, seg, ss);
    benchmark::DoNotOptimize(seg.candidates.data());
  }
}
BENCHMARK(BM_FrontEndFixed)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_FrontEndAuto(benchmark::State& state) {
  const sensor::Frame& f = timing_scene().frame;
  pipeline::PipelineConfig config;
  pipeline::HeightMap map;
  pipeline::HeightMapScratch hs;
  pipeline::NoiseEstimate noise;
  pipeline::NoiseScratch ns;
  pipeline::Container container;
  pipeline::ContainerScratch cs;
  Image<std::uint8_t> inside;
  const Image<std::uint8_t> whole_frame;
  pipeline::Segmentation seg;
  pipeline::SegmentationScratch ss;
  const double pitch = 350.0 / f.camera.fx;
  bool found = false;
  for (auto _ : state) {
    pipeline::make_height_map(f.depth_mm, config.height_map, map, hs);
    pipeline::estimate_noise(f.depth_mm, f.camera, config.noise, noise, ns);
    pipeline::find_container(ns.patches, noise.sigma_at(map.median_depth_mm), config.container, container, cs);
    found = container.found;
    if (found) {
      pipeline::container_inside(f.depth_mm, f.camera, container, config.container, inside);
      pipeline::heights_from_plane(f.depth_mm, f.camera, container.floor.normal, container.floor.offset, map);
    }
    pipeline::segment(map, config.segmentation, found ? inside : whole_frame, pitch, seg, ss, &noise,
                      map.median_depth_mm);
    benchmark::DoNotOptimize(seg.candidates.data());
  }
  state.counters["container_found"] = found;
}
BENCHMARK(BM_FrontEndAuto)->Unit(benchmark::kMicrosecond)->UseRealTime();

// The whole pipeline (depth to ranked grasps, two-finger, the default kernel) in the steady state
// of a GraspPlanner: the old front end (fixed tolerances, the whole frame: no noise estimate, no
// container search) against the default one. The difference of the medians is what the new
// front end adds to the pipeline.
void planner_benchmark(benchmark::State& state, bool automatic) {
  const sensor::Frame& f = timing_scene().frame;
  static const pipeline::GripperDescription gripper =
      pipeline::load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/two_finger.json");
  pipeline::PipelineConfig config;
  if (!automatic) {
    config.segmentation.edge_threshold_mm = 2.0;
    config.segmentation.plane_rms_tolerance_mm = 0.5;
    config.graspability.vacuum_max_plane_rms_mm = 0.5;
    config.segmentation.workspace_auto = false;
  }
  pipeline::GraspPlanner planner(gripper, config);
  planner.plan(f.depth_mm, f.camera);  // the first frame prepares everything
  for (auto _ : state) benchmark::DoNotOptimize(planner.plan(f.depth_mm, f.camera).grasps.data());
  state.counters["container_found"] = planner.result().container.found;
  state.counters["noise_ms"] = planner.result().times.noise_ms;
  state.counters["container_ms"] = planner.result().times.container_ms;
}
void BM_PlannerFixed(benchmark::State& state) { planner_benchmark(state, false); }
void BM_PlannerAuto(benchmark::State& state) { planner_benchmark(state, true); }
BENCHMARK(BM_PlannerFixed)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_PlannerAuto)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_SegmentationQuality(benchmark::State& state) {
  const double scale = state.range(0) / 100.0;
  const int count = static_cast<int>(state.range(1));
  const double tau = state.range(2) / 10.0;  // 0 = auto
  static const pipeline::GripperDescription gripper =
      pipeline::load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/two_finger.json");
  pipeline::PipelineConfig pc;
  pc.segmentation.max_candidates = 30;
  if (tau > 0) pc.segmentation.edge_threshold_mm = tau;
  analysis::SegmentationQuality total;
  double tau_used = 0;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    const datasets::GeneratedScene scene = datasets::generate_scene(pile_config(count, scale, seed++), 0);
    const sensor::Frame& f = scene.frame;
    const pipeline::PipelineResult r = pipeline::run_pipeline(f.depth_mm, f.camera, gripper, pc);
    const analysis::SegmentationQuality q = analysis::measure_segmentation(
        r, f.instance_id, f.ideal_depth_mm, f.camera, f.camera_pose, datasets::kBinInstanceId);
    total.candidates += q.candidates;
    total.pure_candidates += q.pure_candidates;
    total.top_layer_parts += q.top_layer_parts;
    total.found_parts += q.found_parts;
    total.grasps_on_bin_wall += q.grasps_on_bin_wall;
    total.bin_candidates += q.bin_candidates;
    tau_used += r.segmentation.edge_threshold_mm;
  }
  state.counters["tau_mm"] = benchmark::Counter(tau_used, benchmark::Counter::kAvgIterations);
  state.counters["bin_candidates"] = total.bin_candidates;
  state.counters["purity"] = total.purity();
  state.counters["recall"] = total.recall();
  state.counters["candidates"] = benchmark::Counter(total.candidates, benchmark::Counter::kAvgIterations);
  state.counters["top_parts"] = benchmark::Counter(total.top_layer_parts, benchmark::Counter::kAvgIterations);
  state.counters["wall_grasps"] = total.grasps_on_bin_wall;
}
BENCHMARK(BM_SegmentationQuality)
    ->ArgsProduct({{50, 100, 200, 400}, {10, 20, 30}, {0}})
    ->ArgsProduct({{100, 200}, {30}, {20, 25, 30, 35}})
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
BENCHMARK_MAIN();
