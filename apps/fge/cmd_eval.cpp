// `fge eval`: bin-clearing trials judged in simulation, reported in the form of the paper's Table I.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "fge/analysis/report.h"
#include "fge/analysis/trials.h"
#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/core/parallel.h"
#include "fge/datasets/config.h"
#include "fge/datasets/dataset.h"
#include "fge/kernels/registry.h"

namespace fge::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

struct EvalOptions {
  std::string grippers, parts, dataset, grasps, planner = "fge", planner_cmd, kernel = "auto", config, scene_config;
  std::string judge_config;
  std::string out, shard;
  std::vector<std::string> sweeps, merge;
  std::uint64_t seed = 1;
  int count = 0, attempts = 100, episode_attempts = 20, refill_below = 10, top = 1, threads = 1;
  int graspable_drops = 24, graspable_judged = 64;
  bool force = false, quiet = false;
};

// A value of a sweep: a number, true/false, or a string.
Json sweep_value(const std::string& text) {
  if (text == "true") return true;
  if (text == "false") return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end && *end == '\0' && !text.empty()) {
    if (v == std::floor(v) && std::abs(v) < 1e15 && text.find_first_of(".eE") == std::string::npos)
      return static_cast<std::int64_t>(v);
    return v;
  }
  return text;
}

struct Setting {
  std::string label;                         // "graspability.gaussian_sigma=2, ..."
  std::vector<std::pair<std::string, Json>> values;  // key path -> value
};

// --sweep KEY=V1,V2 ... (several: every combination). Keys are pipeline configuration paths
// ("graspability.gaussian_sigma") or gripper fields ("gripper.contact_min_count").
std::vector<Setting> sweep_settings(const std::vector<std::string>& sweeps) {
  std::vector<Setting> settings = {Setting{}};
  for (const std::string& s : sweeps) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == s.size())
      throw Error("--sweep " + s, "expected KEY=V1,V2,... (e.g. graspability.gaussian_sigma=1,2,4)");
    const std::string key = s.substr(0, eq);
    const auto values = split_list(s.substr(eq + 1));
    if (values.empty()) throw Error("--sweep " + s, "no values");
    std::vector<Setting> next;
    for (const Setting& base : settings)
      for (const std::string& v : values) {
        Setting t = base;
        t.label += (t.label.empty() ? "" : ", ") + key + "=" + v;
        t.values.emplace_back(key, sweep_value(v));
        next.push_back(t);
      }
    settings = std::move(next);
  }
  return settings;
}

// Applies a setting to a row's pipeline configuration and gripper (through their JSON forms, so
// every value is checked as a configuration file's would be).
void apply_setting(const Setting& setting, analysis::TrialRow& row) {
  Json pipeline = pipeline::to_json(row.pipeline);
  Json gripper = pipeline::to_json(row.gripper);
  for (const auto& [key, value] : setting.values) {
    const auto parts = split_list(key, '.');
    const std::string where = "--sweep " + key;
    if (parts.size() == 2 && parts[0] == "gripper") {
      if (!gripper.contains(parts[1])) throw Error(where, "the gripper description has no field \"" + parts[1] + "\"");
      gripper[parts[1]] = value;
    } else if (parts.size() == 2 && pipeline.contains(parts[0]) && pipeline[parts[0]].is_object()) {
      if (!pipeline[parts[0]].contains(parts[1]))
        throw Error(where, "section \"" + parts[0] + "\" of the pipeline configuration has no key \"" + parts[1] + "\"");
      pipeline[parts[0]][parts[1]] = value;
    } else if (parts.size() == 1 && pipeline.contains(parts[0]) && !pipeline[parts[0]].is_object()) {
      pipeline[parts[0]] = value;
    } else {
      throw Error(where, "unknown key: use a pipeline configuration path (section.key, e.g. "
                         "graspability.gaussian_sigma) or gripper.FIELD");
    }
  }
  pipeline::PipelineConfig c;
  pipeline::from_json(pipeline, c, "--sweep " + setting.label);
  pipeline::validate(c);
  row.pipeline = c;
  row.gripper = pipeline::gripper_from_json(gripper, "--sweep " + setting.label);
  row.variant = setting.label;
}

std::string shell_word(const std::string& s) {
  if (!s.empty() && s.find_first_of(" \t\n'\"\\$`{}*?;&|<>()#~") == std::string::npos) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The command line without the flags that cannot change a result, so a report is the same bytes
// whatever --threads, --shard, --out or --force.
std::string normalised_command() {
  static const std::map<std::string, bool> execution_only = {
      {"--threads", true}, {"-j", true}, {"--shard", true}, {"--out", true}, {"-o", true}, {"--force", false}, {"--quiet", false}};
  const auto& args = arguments();
  std::string out;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string a = args[i];
    const auto eq = a.find('=');
    const std::string flag = a.starts_with("--") && eq != std::string::npos ? a.substr(0, eq) : a;
    const auto it = execution_only.find(flag);
    if (it != execution_only.end()) {
      if (it->second && eq == std::string::npos) ++i;  // skip its value too
      continue;
    }
    out += (out.empty() ? "" : " ") + (i == 0 ? std::string("fge") : shell_word(a));
  }
  return out;
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  if (!(in >> a >> b >> c)) return "unknown";
  return a + " " + b + " " + c;
}

void prepare_out(const EvalOptions& o) {
  if (o.out.empty()) throw Error("--out", "is required (the report directory)");
  const fs::path out(o.out);
  if (fs::exists(out / "records.json") && !o.force)
    throw Error(o.out, "already holds an `fge eval` output (use --force to replace it)");
  if (fs::exists(out) && !fs::is_directory(out)) throw Error(o.out, "exists and is not a directory");
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw Error(o.out, "cannot create the output directory");
}

class ProgressBar {
 public:
  explicit ProgressBar(bool quiet) : quiet_(quiet), start_(std::chrono::steady_clock::now()) {}
  void operator()(int done, int total) {
    if (quiet_) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const int width = 30, filled = total ? width * done / total : width;
    std::fprintf(stderr, "\rfge eval: [%s%s] %3d%% %d/%d, %.1f s, ~%.0f s left   ", std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), total ? 100 * done / total : 100, done, total, s,
                 done ? s * (total - done) / done : 0.0);
    std::fflush(stderr);
  }
  void finish() {
    if (!quiet_) std::fprintf(stderr, "\n");
  }

 private:
  bool quiet_;
  std::chrono::steady_clock::time_point start_;
};

analysis::TrialConfig make_config(const EvalOptions& o, const CLI::App& app) {
  analysis::TrialConfig config;
  config.seed = o.seed;
  if (!o.scene_config.empty()) config.scene = datasets::load_dataset_config(o.scene_config);
  if (app.count("--count")) config.scene.pile.count = o.count;
  if (!o.judge_config.empty()) config.judge = analysis::judge_options_from_json(json::read_file(o.judge_config), o.judge_config);
  config.attempts = o.attempts;
  config.episode_attempts = o.episode_attempts;
  config.graspable.drops = o.graspable_drops;
  config.graspable.max_judged = o.graspable_judged;
  config.planner.name = o.planner_cmd.empty() ? o.planner : "command";
  if (!o.planner_cmd.empty() && app.count("--planner") && o.planner != "command")
    throw Error("--planner-cmd", "given with --planner " + o.planner + " (a command is its own planner)");
  config.planner.command = o.planner_cmd;
  config.planner.work_dir = (fs::path(o.out) / "planner_work").string();
  config.dataset_dir = o.dataset;
  config.grasps_dir = o.grasps;
  config.static_top = o.top;

  pipeline::PipelineConfig pipeline_config = o.config.empty() ? pipeline::PipelineConfig{} : pipeline::load_pipeline_config(o.config);
  if (o.config.empty() || app.count("--kernel")) pipeline_config.graspability.kernel = o.kernel;
  pipeline::validate(pipeline_config);

  std::vector<datasets::PartSpec> families;
  std::string dataset_family;
  if (!o.dataset.empty()) {
    if (!o.parts.empty()) throw Error("--parts", "cannot be combined with --dataset (the dataset's scenes hold the parts)");
    if (app.count("--count")) throw Error("--count", "cannot be combined with --dataset (its scenes hold the piles)");
    if (!o.scene_config.empty()) throw Error("--scene-config", "cannot be combined with --dataset (it has its own)");
    const datasets::Dataset dataset = datasets::Dataset::open(o.dataset);
    config.scene = dataset.config();
    for (const auto& p : config.scene.pile.parts) dataset_family += (dataset_family.empty() ? "" : "+") + (p.name.empty() ? p.kind : p.name);
  } else {
    if (!o.grasps.empty()) throw Error("--grasps", "needs --dataset (the scenes the grasps were planned on)");
    families = parts_from_flag(o.parts.empty() ? "nut" : o.parts);
  }
  // The default refill level never exceeds a small bin's count; a given one is checked as given.
  config.refill_below = app.count("--refill-below") ? o.refill_below : std::min(o.refill_below, config.scene.pile.count);
  const auto gripper_names = split_list(o.grippers);
  if (gripper_names.empty()) throw Error("--gripper", "no gripper given");
  const std::vector<Setting> settings = sweep_settings(o.sweeps);
  const std::size_t family_count = o.dataset.empty() ? families.size() : 1;
  for (std::size_t f = 0; f < family_count; ++f)
    for (const std::string& g : gripper_names) {
      const std::string path = resolve_gripper(g);
      for (const Setting& s : settings) {
        analysis::TrialRow row;
        if (o.dataset.empty()) {
          row.family = families[f].name.empty() ? families[f].kind : families[f].name;
          row.parts = {families[f]};
        } else {
          row.family = dataset_family;
          row.parts = config.scene.pile.parts;
        }
        row.gripper_name = fs::path(path).stem().string();
        row.gripper = pipeline::load_gripper(path);
        row.pipeline = pipeline_config;
        if (!s.values.empty()) apply_setting(s, row);
        config.rows.push_back(row);
      }
    }
  config.validate();
  return config;
}

Json run_record(const EvalOptions& o, double wall_s, const std::string& load_start) {
  return {{"command", invocation()},
          {"threads", resolve_threads(o.threads)},
          {"shard", o.shard.empty() ? std::string("0/1") : o.shard},
          {"wall_s", wall_s},
          {"load_average", load_start + " at the start, " + load_average() + " at the end"}};
}

void run_merge(const EvalOptions& o) {
  prepare_out(o);
  std::vector<analysis::TrialRecords> shards;
  Json runs = Json::array();
  for (const std::string& dir : o.merge) {
    Json timing;
    shards.push_back(analysis::read_records(dir, &timing));
    analysis::attach_timing(shards.back(), timing, (fs::path(dir) / "timing.json").string());
    if (timing.is_object() && timing.contains("runs"))
      for (const Json& r : timing.at("runs")) runs.push_back(r);
  }
  const analysis::TrialRecords merged = analysis::merge_records(shards, o.merge);
  runs.push_back({{"command", invocation()}, {"threads", 1}, {"shard", "merge"}, {"wall_s", 0.0}});
  analysis::write_timing(analysis::timing_json(merged, runs), o.out);
  analysis::write_report(merged, o.out);
  std::cout << "fge eval: merged " << o.merge.size() << " shards into " << o.out << " (report.md, report.csv, report.json, report.png)\n";
}

void run_eval(const EvalOptions& o, const CLI::App& app) {
  if (!o.merge.empty()) {
    for (const char* flag : {"--gripper", "--parts", "--dataset", "--grasps", "--shard", "--sweep"})
      if (app.count(flag)) throw Error("--merge", std::string("takes shard directories only, not ") + flag);
    return run_merge(o);
  }
  const std::string load_start = load_average();
  const auto start = std::chrono::steady_clock::now();
  const analysis::TrialConfig config = make_config(o, app);
  const analysis::Shard shard = o.shard.empty() ? analysis::Shard{} : analysis::parse_shard(o.shard);
  prepare_out(o);

  const int unit_count = static_cast<int>(analysis::work_units(config).size());
  const std::vector<int> units = analysis::shard_units(unit_count, shard);
  if (!o.quiet)
    std::cerr << "fge eval: " << config.rows.size() << " rows x " << config.attempts << " attempts, planner "
              << config.planner.name << ", " << units.size() << " of " << unit_count << " units (shard "
              << shard.index << "/" << shard.count << "), " << resolve_threads(o.threads) << " thread(s)\n";
  ProgressBar bar(o.quiet);
  analysis::RunOptions run;
  run.threads = o.threads;
  run.progress = [&](int done, int total) { bar(done, total); };
  analysis::TrialRecords records;
  records.version = FGE_VERSION;
  records.command = normalised_command();
  records.config = analysis::to_json(config);
  records.unit_count = unit_count;
  records.shard = shard;
  records.units = analysis::run_units(config, units, run);
  bar.finish();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Json runs = Json::array({run_record(o, wall_s, load_start)});
  analysis::write_timing(analysis::timing_json(records, runs), o.out);
  analysis::write_report(records, o.out);
  std::error_code ec;
  fs::remove_all(fs::path(o.out) / "planner_work", ec);

  if (shard.count > 1) {
    std::cout << "fge eval: shard " << shard.index << "/" << shard.count << " done in " << wall_s << " s: " << o.out
              << "/records.json (merge the shards with `fge eval --merge DIR... --out DIR`)\n";
    return;
  }
  std::cout << "fge eval: " << wall_s << " s; wrote " << o.out << "/report.md (and .csv, .json, .png, timing.md)\n";
  for (const analysis::TableRow& r : analysis::table_rows(records)) {
    std::printf("  %-14s %-16s %s graspable %5s  grasping %5.1f (%4.1f)  success %5s", r.family.c_str(), r.gripper.c_str(),
                r.variant.c_str(), r.graspable_rate ? (std::to_string(static_cast<int>(std::lround(*r.graspable_rate)))).c_str() : "-",
                r.grasping_rate, r.multiple_rate,
                r.success_rate ? (std::to_string(static_cast<int>(std::lround(*r.success_rate)))).c_str() : "-");
    std::printf("\n");
  }
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  std::string kernels;
  for (const auto& n : kernels::kernel_names()) kernels += (kernels.empty() ? "" : "|") + n;
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Bin-clearing trials judged in simulation, reported in the form of the paper's Table I.\n"
      "Each attempt renders the pile with the structured-light sensor, plans on that frame, and judges\n"
      "the best grasp against the ground truth with physics (Bullet): a pick takes the lifted parts\n"
      "out and the rest re-settles; a failure leaves the pile as physics left it; the bin is topped up\n"
      "when it runs low; a frame without a grasp is a failure. Per part family and gripper the report\n"
      "gives the graspable rate (stable poses of the lone part with a successful grasp), the grasping\n"
      "rate (multiple picks) and the success rate (= grasping / graspable), as the paper defines them.\n"
      "Writes DIR/report.md, report.csv, report.json, report.png, attempts.csv, poses.csv, records.json\n"
      "(byte-identical for the same seed and configuration, whatever --threads or --shard) and\n"
      "timing.md / timing.json (pipeline time per attempt, attempts per second, command lines).\n\n"
      "  fge eval --gripper two_finger,vacuum --parts nut,l_bracket --attempts 100 --out out/table1\n"
      "  fge eval --gripper two_finger --parts nut --planner highest --out out/highest\n"
      "  fge eval --gripper two_finger --parts nut --sweep graspability.gaussian_sigma=1,2,4,8 --out out/sigma\n"
      "  fge eval --gripper vacuum --dataset data/piles --grasps my_planner_out --out out/static\n"
      "  fge eval ... --shard 0/4 --out s0;  ...;  fge eval --merge s0 s1 s2 s3 --out all");
  cmd->add_option("--gripper,-g", o->grippers, "Gripper(s), comma-separated: JSON files or shipped names (two_finger, vacuum, ...)");
  cmd->add_option("--parts,-p", o->parts,
                  "Part families, comma-separated (one Table I row each, piled alone): " + part_kinds_text() +
                      ",\nor .stl files (default nut)");
  cmd->add_option("--count", o->count, "Parts in a full bin (default " + shown(datasets::DatasetConfig{}.pile.count) + ", or the --scene-config's)")->check(CLI::Range(1, 2000));
  cmd->add_option("--seed,-s", o->seed, "Seed of every pile, render and random choice")->capture_default_str();
  cmd->add_option("--scene-config", o->scene_config, "Scene configuration JSON as for `fge gen --config` (bin, physics, sensor, count)");
  cmd->add_option("--dataset", o->dataset, "Start the episodes from this dataset's scenes (an `fge gen` output) instead of fresh piles");
  cmd->add_option("--grasps", o->grasps,
                  "With --dataset: a static benchmark, no clearing: DIR/NNNNNN/grasps.json per scene (fge's schema, as\n"
                  "`fge grasp --out DIR/NNNNNN` writes it), each scene's first --top grasps judged on the untouched scene");
  cmd->add_option("--top", o->top, "With --grasps: grasps judged per scene (each on the untouched scene)")->capture_default_str();
  cmd->add_option("--planner", o->planner, "fge (the paper's method), random or highest (baselines)")->capture_default_str();
  cmd->add_option("--planner-cmd", o->planner_cmd,
                  "Another planner as a process per attempt: 'CMD {depth} {camera} {out}' gets a 16-bit depth PNG and\n"
                  "a BOP camera.json, and must write {out}/grasps.json in fge's schema (best grasp first)");
  cmd->add_option("--attempts,-n", o->attempts, "Attempts per row (the paper: 100)")->capture_default_str();
  cmd->add_option("--episode-attempts", o->episode_attempts, "Attempts on one pile before a fresh one (a unit of work)")
      ->capture_default_str();
  cmd->add_option("--refill-below", o->refill_below, "Top the bin up to the full count when fewer parts remain")
      ->capture_default_str();
  cmd->add_option("--kernel", o->kernel, "Count kernel: " + kernels + " (results never depend on it)")->capture_default_str();
  cmd->add_option("--config", o->config, "Pipeline configuration JSON (as for `fge grasp --config`)");
  cmd->add_option("--judge-config", o->judge_config,
                  "Judge options JSON (analysis/judge.h JudgeOptions by name, e.g. {\"grip_force_n\": 30}; others default)");
  cmd->add_option("--sweep", o->sweeps,
                  "KEY=V1,V2,...: one row per value (every combination for several), on the same piles; KEY is a\n"
                  "pipeline configuration path (graspability.gaussian_sigma) or gripper.FIELD. Writes sweep.md/.png too");
  cmd->add_option("--graspable-drops", o->graspable_drops, "Lone drops per family for the graspable rate (0 = not measured)")
      ->capture_default_str();
  cmd->add_option("--graspable-judged", o->graspable_judged, "Grasps judged per stable pose before it counts as not graspable")
      ->capture_default_str();
  cmd->add_option("--threads,-j", o->threads, "Units (episodes, studies) in parallel; 0 = all cores; results never depend on it")
      ->capture_default_str();
  cmd->add_option("--shard", o->shard, "I/N: run shard I of N (units congruent to I mod N); merge the shards with --merge");
  cmd->add_option("--merge", o->merge, "Shard output directories to merge into --out (the same report as one run)")->expected(1, -1);
  cmd->add_option("--out,-o", o->out, "Output directory");
  cmd->add_flag("--force", o->force, "Replace an earlier `fge eval` output in --out");
  cmd->add_flag("--quiet,-q", o->quiet, "No progress bar");
  cmd->callback([o, cmd] { run_eval(*o, *cmd); });
}

}  // namespace fge::cli
