// Scene generation rates: physics piling alone (10 and 30 parts) and the whole scene (pile +
// structured-light render at 640x480), reported as scenes per second. Each iteration is a new
// scene index, so the rate averages over different piles.

#include <benchmark/benchmark.h>

#include "fge/datasets/generate.h"

namespace {

using fge::datasets::DatasetConfig;

DatasetConfig mixed_config(int count) {
  DatasetConfig config;
  config.pile.parts = {{.kind = "nut"}, {.kind = "washer"}, {.kind = "bolt"}};
  config.pile.count = count;
  config.sensor.threads = 1;
  return config;
}

void report(benchmark::State& state, long long parts, long long steps) {
  state.SetItemsProcessed(state.iterations());  // items = scenes
  state.counters["parts_per_scene"] = benchmark::Counter(double(parts) / double(state.iterations()));
  state.counters["steps_per_scene"] = benchmark::Counter(double(steps) / double(state.iterations()));
}

void BM_PilePartsIntoBin(benchmark::State& state) {
  const DatasetConfig config = mixed_config(static_cast<int>(state.range(0)));
  const auto models = fge::datasets::make_models(config);
  fge::datasets::GenerateOptions options;
  options.render = false;
  int scene = 0;
  long long parts = 0, steps = 0;
  for (auto _ : state) {
    auto generated = fge::datasets::generate_scene(config, models, scene++, options);
    parts += generated.pile.parts.size();
    steps += generated.pile.steps;
    benchmark::DoNotOptimize(generated.pile.parts.data());
  }
  report(state, parts, steps);
}
BENCHMARK(BM_PilePartsIntoBin)->Arg(10)->Arg(30)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GenerateScene(benchmark::State& state) {
  const DatasetConfig config = mixed_config(static_cast<int>(state.range(0)));
  const auto models = fge::datasets::make_models(config);
  fge::datasets::GenerateOptions options;
  options.sensor_threads = 1;
  int scene = 0;
  long long parts = 0, steps = 0;
  for (auto _ : state) {
    auto generated = fge::datasets::generate_scene(config, models, scene++, options);
    parts += generated.pile.parts.size();
    steps += generated.pile.steps;
    benchmark::DoNotOptimize(generated.frame.depth_mm.data());
  }
  report(state, parts, steps);
}
BENCHMARK(BM_GenerateScene)->Arg(10)->Arg(30)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
