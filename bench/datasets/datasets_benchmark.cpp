// Scene generation split into its stages, for piles of the default part mix (pile.h), everything
// on one thread, reported as scenes per second (CPU time of the one thread). Arguments: the part
// count and the bin: 0 = the default parts box (80 x 60 mm; 30 and 50 parts), 1 = the 160 x 120 mm
// tote (100, 200 and 300 parts: they do not fit into the parts box):
//   BM_Pile/N         physics only: dropping and settling the pile (pile_parts);
//   BM_Render/N       the structured-light render of a pile made once (sensor::render, 640 x 480);
//   BM_WriteScene/N   one whole scene written by write_dataset (pile + render + ground truth +
//                     files), so writing is what it takes beyond the other two.
// Each iteration is a new scene (index or seed), so the rates average over different piles.

#include <filesystem>
#include <map>
#include <utility>
#include <string>
#include <unistd.h>

#include <benchmark/benchmark.h>

#include "fge/core/random.h"
#include "fge/datasets/dataset.h"
#include "fge/datasets/generate.h"
#include "fge/raycast_sensor/sensor.h"

namespace {

using fge::datasets::DatasetConfig;

DatasetConfig config_of(int count, int bin) {
  DatasetConfig config;
  if (bin == 1) config.pile.bin = fge::datasets::BinConfig{};
  config.pile.count = count;
  config.sensor.threads = 1;
  return config;
}

void report(benchmark::State& state, long long parts, long long steps, double layers = 0, double resting = 0) {
  const double n = double(state.iterations());
  state.SetItemsProcessed(state.iterations());  // items = scenes
  state.counters["parts"] = benchmark::Counter(double(parts) / n);
  state.counters["steps"] = benchmark::Counter(double(steps) / n);
  if (layers > 0) {
    state.counters["layers"] = benchmark::Counter(layers / n);    // mean layers at the centre
    state.counters["on_parts"] = benchmark::Counter(resting / n); // mean share resting on parts
  }
}

void run_piles(benchmark::State& state, const DatasetConfig& config) {
  const auto models = fge::datasets::make_models(config);
  // Every iteration of every repetition piles the next scene, so the median over repetitions is
  // over different piles.
  static std::map<std::pair<long, long>, int> next_scene;
  int& scene = next_scene[{state.range(0), state.range(1)}];
  long long parts = 0, steps = 0;
  double layers = 0, resting = 0;
  for (auto _ : state) {
    const auto pile = fge::datasets::pile_parts(config.pile, models, fge::derive_key(config.seed, scene++));
    parts += pile.parts.size();
    steps += pile.steps;
    layers += pile.stats.layers_at_centre;
    resting += pile.stats.resting_on_parts;
    benchmark::DoNotOptimize(pile.parts.data());
  }
  report(state, parts, steps, layers, resting);
}

void sizes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"parts", "tote"});
  for (const int n : {30, 50}) b->Args({n, 0});
  for (const int n : {100, 200, 300}) b->Args({n, 1});
}

void BM_Pile(benchmark::State& state) {
  run_piles(state, config_of(static_cast<int>(state.range(0)), static_cast<int>(state.range(1))));
}
BENCHMARK(BM_Pile)->Apply(sizes)->Unit(benchmark::kMillisecond);

void BM_Render(benchmark::State& state) {
  const DatasetConfig config = config_of(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const auto models = fge::datasets::make_models(config);
  fge::datasets::GenerateOptions options;
  options.render = false;
  const auto piled = fge::datasets::generate_scene(config, models, 0, options);
  fge::sensor::SensorConfig sensor = config.sensor;
  sensor.threads = 1;
  std::uint64_t key = 0;
  for (auto _ : state) {
    const auto frame = fge::sensor::render(piled.scene, sensor, key++);
    benchmark::DoNotOptimize(frame.depth_mm.data());
  }
  report(state, static_cast<long long>(piled.pile.parts.size()), 0);
}
BENCHMARK(BM_Render)->Apply(sizes)->Unit(benchmark::kMillisecond);

void BM_WriteScene(benchmark::State& state) {
  DatasetConfig config = config_of(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("fge_bench_write_" + std::to_string(::getpid()))).string();
  fge::datasets::WriteOptions options;
  options.threads = 1;
  options.force = true;
  long long parts = 0, steps = 0;
  for (auto _ : state) {
    ++config.seed;
    const auto summary = fge::datasets::write_dataset(config, 1, dir, options);
    parts += summary.parts;
    steps += summary.steps;
  }
  std::filesystem::remove_all(dir);
  report(state, parts, steps);
}
BENCHMARK(BM_WriteScene)->Apply(sizes)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
