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

#include <algorithm>
#include <map>
#include <numbers>
#include <string>
#include <tuple>

#include "fge/analysis/segmentation_quality.h"
#include "fge/core/random.h"
#include "fge/datasets/generate.h"
#include "fge/pipeline/pipeline.h"

namespace {

using namespace fge;

datasets::DatasetConfig pile_config(int count, double noise_scale, std::uint64_t seed) {
  datasets::DatasetConfig config;
  config.seed = seed;
  // The 160 x 120 mm tote (issue 11's frames): in the default parts box's deep pile no container
  // is found (datasets/README.md "Default pile"), so the new front end would skip its inside and
  // floor-plane stages and the timing would not measure them.
  config.pile.bin = datasets::BinConfig{};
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

// The front end's results and scratch, reused frame after frame.
struct FrontEndBuffers {
  pipeline::PipelineConfig config;
  pipeline::HeightMap map;
  pipeline::HeightMapScratch hs;
  pipeline::NoiseEstimate noise;
  pipeline::NoiseScratch ns;
  pipeline::Container container;
  pipeline::ContainerScratch cs;
  Image<std::uint8_t> inside;
};

void BM_FrontEndAuto(benchmark::State& state) {
  const sensor::Frame& f = timing_scene().frame;
  FrontEndBuffers b;
  auto& [config, map, hs, noise, ns, container, cs, inside] = b;
  const Image<std::uint8_t> whole_frame;
  pipeline::Segmentation seg;
  pipeline::SegmentationScratch ss;
  pipeline::SpeckScratch specks;
  const double pitch = 350.0 / f.camera.fx;
  bool found = false;
  for (auto _ : state) {
    pipeline::make_height_map(f.depth_mm, config.height_map, map, hs);
    pipeline::estimate_noise(f.depth_mm, f.camera, config.noise, noise, ns);
    // The speck filter (the generated frame has none, so its cost is the search alone).
    benchmark::DoNotOptimize(pipeline::find_specks(f.depth_mm, f.camera, config.depth.speck_max_px,
                                                   config.depth.speck_min_aspect, 2.0, specks).islands);
    pipeline::find_container(ns.patches, noise.sigma_at(map.median_depth_mm), config.container, container, cs);
    found = container.found;
    if (found) {
      pipeline::container_inside(f.depth_mm, f.camera, container, config.container, inside, cs);
      pipeline::heights_from_plane(f.depth_mm, f.camera, container.floor.normal, container.floor.offset, map);
    }
    pipeline::segment(map, config.segmentation, found ? inside : whole_frame, pitch, seg, ss, &noise,
                      map.median_depth_mm);
    benchmark::DoNotOptimize(seg.candidates.data());
  }
  state.counters["container_found"] = found;
}
BENCHMARK(BM_FrontEndAuto)->Unit(benchmark::kMicrosecond)->UseRealTime();

// The new front end's stages one by one, on the same frame (what BM_FrontEndAuto adds up):
// the noise estimate (patch fits), the container search on its patches, the inside region, and
// heights from the fitted floor plane.
struct FrontEndStages : FrontEndBuffers {
  double sigma = 0;
  FrontEndStages() {
    const sensor::Frame& f = timing_scene().frame;
    pipeline::make_height_map(f.depth_mm, config.height_map, map, hs);
    pipeline::estimate_noise(f.depth_mm, f.camera, config.noise, noise, ns);
    sigma = noise.sigma_at(map.median_depth_mm);
    pipeline::find_container(ns.patches, sigma, config.container, container, cs);
    pipeline::container_inside(f.depth_mm, f.camera, container, config.container, inside, cs);
  }
};
void BM_FrontEndNoise(benchmark::State& state) {
  const sensor::Frame& f = timing_scene().frame;
  FrontEndStages s;
  for (auto _ : state) {
    pipeline::estimate_noise(f.depth_mm, f.camera, s.config.noise, s.noise, s.ns);
    benchmark::DoNotOptimize(s.noise.bins.data());
  }
  state.counters["patches"] = static_cast<double>(s.ns.patches.size());
}
void BM_FrontEndSpecks(benchmark::State& state) {
  const sensor::Frame& f = timing_scene().frame;
  FrontEndStages s;
  pipeline::SpeckScratch specks;
  int islands = 0;
  for (auto _ : state) {
    islands = pipeline::find_specks(f.depth_mm, f.camera, s.config.depth.speck_max_px, s.config.depth.speck_min_aspect,
                                    2.0, specks).islands;
    benchmark::DoNotOptimize(specks.removed.data());
  }
  state.counters["islands"] = islands;
}
void BM_FrontEndContainer(benchmark::State& state) {
  FrontEndStages s;
  for (auto _ : state) {
    pipeline::find_container(s.ns.patches, s.sigma, s.config.container, s.container, s.cs);
    benchmark::DoNotOptimize(s.container.walls.data());
  }
  state.counters["walls"] = static_cast<double>(s.container.walls.size());
}
void BM_FrontEndInside(benchmark::State& state) {
  const sensor::Frame& f = timing_scene().frame;
  FrontEndStages s;
  for (auto _ : state) {
    pipeline::container_inside(f.depth_mm, f.camera, s.container, s.config.container, s.inside, s.cs);
    benchmark::DoNotOptimize(s.inside.data());
  }
}
void BM_FrontEndHeightsFromPlane(benchmark::State& state) {
  const sensor::Frame& f = timing_scene().frame;
  FrontEndStages s;
  for (auto _ : state) {
    pipeline::heights_from_plane(f.depth_mm, f.camera, s.container.floor.normal, s.container.floor.offset, s.map);
    benchmark::DoNotOptimize(s.map.height.data());
  }
}
BENCHMARK(BM_FrontEndNoise)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_FrontEndSpecks)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_FrontEndContainer)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_FrontEndInside)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_FrontEndHeightsFromPlane)->Unit(benchmark::kMicrosecond)->UseRealTime();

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

// Piles kept between benchmarks: the physics (the slow part) runs once per (mix, parts, seed), and
// every noise level renders the same pile, so the cells of a table differ only in what they vary.
enum class Mix { bench = 0, real = 1 };  // box/nut/L-bracket/cylinder, or the library's default pile

datasets::DatasetConfig quality_config(Mix mix, int count, double noise_scale, std::uint64_t seed) {
  datasets::DatasetConfig config = pile_config(count, noise_scale, seed);
  if (mix == Mix::real) config.pile.parts = datasets::PileConfig{}.parts;
  return config;
}

const datasets::GeneratedScene& cached_pile(Mix mix, int count, std::uint64_t seed) {
  static std::map<std::tuple<int, int, std::uint64_t>, datasets::GeneratedScene> piles;
  const auto key = std::make_tuple(static_cast<int>(mix), count, seed);
  auto it = piles.find(key);
  if (it == piles.end()) {
    const datasets::DatasetConfig config = quality_config(mix, count, 1.0, seed);
    it = piles.emplace(key, datasets::generate_scene(config, datasets::make_models(config), 0, {.render = false})).first;
  }
  return it->second;
}

// The frame generate_scene would render for the pile at this noise scale (the frames of one noise
// level and pile size are kept while consecutive benchmarks (the tau rules) use them).
const sensor::Frame& cached_frame(Mix mix, int count, double noise_scale, std::uint64_t seed) {
  static std::tuple<int, int, double> current{-1, 0, 0.0};
  static std::map<std::uint64_t, sensor::Frame> frames;
  const auto level = std::make_tuple(static_cast<int>(mix), count, noise_scale);
  if (level != current) frames.clear(), current = level;
  auto it = frames.find(seed);
  if (it == frames.end()) {
    const datasets::GeneratedScene& pile = cached_pile(mix, count, seed);
    sensor::SensorConfig sensor = quality_config(mix, count, noise_scale, seed).sensor;
    it = frames.emplace(seed, sensor::render(pile.scene, sensor, derive_key(pile.scene_key, datasets::kRenderStream))).first;
  }
  return it->second;
}

// BM_SegmentationQuality/<noise %>/<parts>/<tau rule>/<mix>: purity and recall of the default
// pipeline's candidates (K = 30) on `scenes` piles (seeds 1, 2, ...; one iteration each), pooled.
// The tau rule: 0 = the library's auto (noise.h), > 0 = a fixed tau in 0.1 mm, < 0 = the study's
// candidate rule tau = max(2 mm, k sqrt(2) sigma, 3 step) with k = -rule / 10 (sigma and step the
// frame's estimate at the working distance, as auto uses them).
void BM_SegmentationQuality(benchmark::State& state) {
  const double scale = state.range(0) / 100.0;
  const int count = static_cast<int>(state.range(1));
  const int rule = static_cast<int>(state.range(2));
  const Mix mix = static_cast<Mix>(state.range(3));
  static const pipeline::GripperDescription gripper =
      pipeline::load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/two_finger.json");
  analysis::SegmentationQuality total;
  double tau_used = 0, sigma = 0;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    const sensor::Frame& f = cached_frame(mix, count, scale, seed++);
    pipeline::PipelineConfig pc;
    pc.segmentation.max_candidates = 30;
    if (rule > 0) pc.segmentation.edge_threshold_mm = rule / 10.0;
    pipeline::PipelineResult r = pipeline::run_pipeline(f.depth_mm, f.camera, gripper, pc);
    if (rule < 0) {
      const double k = -rule / 10.0;
      pc.segmentation.edge_threshold_mm = std::max({2.0, k * std::numbers::sqrt2 * r.segmentation.noise_sigma_mm,
                                                    3.0 * r.noise.quantisation_step_mm});
      r = pipeline::run_pipeline(f.depth_mm, f.camera, gripper, pc);
    }
    const analysis::SegmentationQuality q = analysis::measure_segmentation(
        r, f.instance_id, f.ideal_depth_mm, f.camera, f.camera_pose, datasets::kBinInstanceId);
    total.candidates += q.candidates;
    total.pure_candidates += q.pure_candidates;
    total.top_layer_parts += q.top_layer_parts;
    total.found_parts += q.found_parts;
    total.grasps_on_bin_wall += q.grasps_on_bin_wall;
    total.bin_candidates += q.bin_candidates;
    tau_used += r.segmentation.edge_threshold_mm;
    sigma += r.segmentation.noise_sigma_mm;
  }
  state.counters["tau_mm"] = benchmark::Counter(tau_used, benchmark::Counter::kAvgIterations);
  state.counters["sigma_mm"] = benchmark::Counter(sigma, benchmark::Counter::kAvgIterations);
  state.counters["bin_candidates"] = total.bin_candidates;
  state.counters["purity"] = total.purity();
  state.counters["recall"] = total.recall();
  state.counters["pure"] = total.pure_candidates;
  state.counters["candidates"] = total.candidates;
  state.counters["found"] = total.found_parts;
  state.counters["top_parts"] = total.top_layer_parts;
  state.counters["wall_grasps"] = total.grasps_on_bin_wall;
}
// The default table: the library's auto rule over noise and pile density, 10 scenes a cell. The
// study of the rule (README "Segmentation quality"): --benchmark_filter=SegmentationQualityStudy.
BENCHMARK(BM_SegmentationQuality)
    ->ArgsProduct({{50, 100, 200, 400}, {10, 20, 30}, {0}, {0}})
    ->ArgsProduct({{100, 200}, {30}, {20}, {0}})
    ->Iterations(10)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
void BM_SegmentationQualityStudy(benchmark::State& state) { BM_SegmentationQuality(state); }
// The study: the library's auto (2 sigmas), fixed 2 mm, and k = 1.5, 2.5, 3.5 and 5 (the rule before
// issue 11's study). The rules vary fastest, so each level's frames are rendered once (ArgsProduct
// would vary the first argument fastest).
void study_cells(benchmark::internal::Benchmark* b) {
  for (int mix : {0, 1})
    for (int count : {10, 20, 30, 40})
      for (int noise : {50, 100, 200, 300, 400})
        for (int rule : {0, 20, -15, -25, -35, -50}) b->Args({noise, count, rule, mix});
}
BENCHMARK(BM_SegmentationQualityStudy)
    ->Apply(study_cells)
    ->Iterations(10)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
BENCHMARK_MAIN();
