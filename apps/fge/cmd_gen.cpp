// `fge gen`: a dataset of piled scenes (physics pile + structured-light render) in BOP layout.

#include <chrono>
#include <filesystem>
#include <cstdint>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "fge/core/error.h"
#include "fge/datasets/config.h"
#include "fge/datasets/dataset.h"
#include "fge/datasets/parts.h"

namespace fge::cli {
namespace {

struct GenOptions {
  std::string out;
  int scenes = 10;
  std::uint64_t seed = 1;
  std::string config_file;
  std::string parts;
  int count = 0;
  int threads = 1;
  bool force = false;
  bool print_config = false;
  std::string split;
  std::string shard;   // "I/N"
  std::string resume;  // DIR of an unfinished run
};

void run_gen(const GenOptions& o, const CLI::App& app) {
  if (!o.resume.empty()) {
    for (const char* flag : {"--out", "--scenes", "--seed", "--config", "--parts", "--count", "--split", "--shard", "--force",
                             "--print-config"})
      if (app.count(flag))
        throw Error(std::string(flag), "cannot be combined with --resume (the run's settings are recorded in " +
                                           o.resume + ".partial)");
  }
  datasets::DatasetConfig config;
  if (!o.config_file.empty()) config = datasets::load_dataset_config(o.config_file);
  if (app.count("--seed")) config.seed = o.seed;
  if (!o.parts.empty()) config.pile.parts = parts_from_flag(o.parts);
  if (app.count("--count")) config.pile.count = o.count;
  if (!o.split.empty()) config.split = o.split;
  config.validate(o.config_file.empty() ? "config" : o.config_file);
  if (o.print_config) {
    std::cout << datasets::to_json(config).dump(2) << "\n";
    return;
  }
  if (o.out.empty() && o.resume.empty()) throw Error("--out", "is required (the dataset directory to create)");
  const datasets::Shard shard = o.shard.empty() ? datasets::Shard{} : datasets::parse_shard(o.shard);

  const auto start = std::chrono::steady_clock::now();
  datasets::WriteOptions write;
  write.threads = o.threads;
  write.force = o.force;
  write.progress = [&](int done, int total) {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double per_scene = seconds / done;
    std::cerr << "\rfge gen: scene " << done << "/" << total << "  " << std::fixed;
    std::cerr.precision(2);
    std::cerr << per_scene << " s/scene, " << (total - done) * per_scene << " s left   " << std::flush;
  };
  datasets::WriteSummary summary;
  const std::string& where = o.resume.empty() ? o.out : o.resume;
  if (!o.resume.empty()) {
    std::cerr << "fge gen: resuming the unfinished run in " << o.resume << ".partial\n";
    summary = datasets::resume_dataset(o.resume, write);
  } else {
    write.shard = shard;
    std::cerr << "fge gen: " << o.scenes << " scenes of " << config.pile.count << " parts, seed " << config.seed;
    if (shard.count > 1) std::cerr << ", shard " << shard.index << "/" << shard.count;
    std::cerr << ", into " << o.out << " ("
              << (o.threads == 0 ? std::string("all cores") : o.threads == 1 ? std::string("1 thread") : std::to_string(o.threads) + " threads")
              << ")\n";
    summary = datasets::write_dataset(config, o.scenes, o.out, write);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cerr << "\nfge gen: wrote " << summary.scenes << " scenes, " << summary.parts << " parts at rest ("
            << summary.fell_out << " fell out of the bin, " << summary.unsettled << " scenes hit the step limit) in ";
  std::cerr.precision(1);
  std::cerr << seconds << " s to " << where << "\n";
  std::cerr.precision(2);
  std::cerr << "fge gen: piles: median " << summary.median_layers_at_centre << " layers at the centre and "
            << 100 * summary.median_resting_on_parts << "% of parts resting on other parts (over scenes), median "
            << "visib_fract " << summary.median_visib_fract << " (over parts)\n";
}

}  // namespace

std::string part_kinds_text() {
  std::string text;
  for (const std::string& kind : datasets::part_kinds()) text += (text.empty() ? "" : ", ") + kind;
  return text;
}

std::vector<datasets::PartSpec> parts_from_flag(const std::string& text) {
  std::vector<datasets::PartSpec> parts;
  for (const std::string& item : split_list(text)) {
    datasets::PartSpec spec;
    if (item.size() > 4 && (item.ends_with(".stl") || item.ends_with(".STL"))) {
      spec.kind = "stl";
      spec.stl_path = item;
      spec.name = std::filesystem::path(item).stem().string();
    } else {
      spec.kind = item;
    }
    datasets::validate(spec, "--parts " + item);
    parts.push_back(spec);
  }
  if (parts.empty()) throw Error("--parts", "no part kinds given");
  return parts;
}

void add_gen_command(CLI::App& app) {
  auto opts = std::make_shared<GenOptions>();
  CLI::App* gen = app.add_subcommand(
      "gen",
      "Generate a dataset of piled scenes: parts dropped into a bin by rigid-body physics (Bullet), each\n"
      "pile rendered by the structured-light sensor, written in BOP layout (camera.json, models/,\n"
      "<split>/<scene>/{scene_camera,scene_gt,scene_gt_info}.json, depth/ and instance/ PNGs) with a\n"
      "manifest.json holding the full configuration and the SHA-256 of every file. Written into\n"
      "DIR.partial and renamed at the end, so an interrupted run never leaves a complete-looking DIR;\n"
      "each scene is written whole (a folder renamed into place), so `--resume DIR` after a crash or\n"
      "kill keeps every finished scene and redoes only those in flight. `--shard I/N` writes only\n"
      "shard I's block of scenes; `fge merge` joins the N shards into the dataset of one run.\n"
      "Scene k depends only on the seed, the configuration and k: the output is byte-identical\n"
      "whatever --threads.");
  gen->add_option("--out,-o", opts->out, "dataset directory to create (refused if it exists, unless --force)");
  gen->add_option("--scenes,-n", opts->scenes, "number of scenes to generate")->check(CLI::Range(1, 10000000));
  gen->add_option("--seed,-s", opts->seed, "random seed of the dataset (overrides the config file's \"seed\"; default " + shown(datasets::DatasetConfig{}.seed) + ")");
  gen->add_option("--config,-c", opts->config_file,
                  "JSON configuration: {\"seed\", \"split\", \"pile\": {\"bin\", \"parts\", \"count\", "
                  "\"drop_height_mm\", \"physics\"}, \"sensor\": {...}}; see --print-config for every key")
      ->check(CLI::ExistingFile);
  gen->add_option("--parts,-p", opts->parts,
                  "part mix, comma separated, equal weights: " + part_kinds_text() +
                      " (default dimensions) or paths to .stl files in mm (overrides the config's \"parts\")");
  gen->add_option("--count", opts->count,
                  "parts per scene (overrides the config's pile.count; default " + shown(datasets::DatasetConfig{}.pile.count) + ")")
      ->check(CLI::Range(1, 2000));
  gen->add_option("--threads,-j", opts->threads, "scenes generated in parallel (0 = all cores; default 1)")
      ->check(CLI::Range(0, 1024));
  gen->add_option("--split", opts->split, "BOP split folder for the scenes (default \"test\")");
  gen->add_option("--shard", opts->shard,
                  "write only shard I of N (I/N, 0 <= I < N): scenes [I*S/N, (I+1)*S/N) of the S --scenes; "
                  "join the shards with `fge merge`");
  gen->add_option("--resume", opts->resume,
                  "continue the unfinished run that was writing DIR (DIR.partial): keeps its finished scenes, "
                  "takes its recorded settings (only --threads may be given)");
  gen->add_flag("--force", opts->force, "replace an existing dataset at --out (only an fge dataset or an empty folder)");
  gen->add_flag("--print-config", opts->print_config,
                "print the effective configuration as JSON (a starting point for --config) and exit");
  gen->callback([opts, gen] { run_gen(*opts, *gen); });
}

}  // namespace fge::cli
