#pragma once
// Bin-clearing trials (issue 7, ALGORITHM.md section 7): the paper's Table I experiment in
// simulation, and the graspable rate of each part family and gripper.
//
// A row of Table I is one part family piled alone and picked by one gripper (and, in a sweep,
// one pipeline setting). Its attempts are run in episodes: an episode starts from a fresh pile of
// `scene.pile.count` parts and then, attempt after attempt,
//   1. tops the bin up to the count when fewer than `refill_below` parts remain (an operator's
//      refill; an empty bin is always refilled),
//   2. renders the pile with the structured-light sensor,
//   3. plans on that frame (the planner sees the depth frame only),
//   4. judges the planned grasp on the ground truth (analysis/judge.h): a pick (single or
//      multiple) takes the lifted parts out, any other outcome leaves the pile as physics left it,
//   5. re-settles what remains (datasets::resettle_pile); parts that end outside the bin leave it.
// A frame without a grasp counts as a failure, as in the paper.
//
// The graspable rate (the paper: "the number of stable poses of the object that is graspable by
// the gripper over the number of all stable poses") is measured in a study per part family and
// gripper: the part is dropped alone onto the empty bin's floor from `graspable.drops` uniformly
// random orientations and settles; rest poses whose up directions (in the part's frame) lie within
// `same_pose_deg` are one stable pose. For each stable pose the search renders the lone part and
// judges grasps on a grid of the part's visible pixels (every `grid_mm`), nearest to the part's
// projected centre of mass first, at `orientations` closing directions over the gripper's period
// (vacuum: one), approaching along the optical axis to the pipeline's depth rule with the
// fingertips `floor_clearance_mm` above the floor; the pose is graspable when one of the first
// `max_judged` grasps is a pick.
//
// Work is split into units: one graspable study per (family, gripper), one unit per episode.
// Every unit's randomness derives from (seed, family, gripper, episode) only, so a unit gives the
// same result whichever shard, thread or run computes it, and the rows of a sweep share their piles.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "fge/analysis/judge.h"
#include "fge/analysis/trials_planners.h"
#include "fge/datasets/config.h"
#include "fge/datasets/dataset.h"
#include "fge/pipeline/pipeline.h"

namespace fge::analysis {

struct TrialRow {
  std::string family;                     // the report's name for the parts (a spec's name, or a dataset's mix)
  std::vector<datasets::PartSpec> parts;  // the pile's part mix (one family for --parts)
  std::string gripper_name;               // as the user named it (shipped name or file stem)
  pipeline::GripperDescription gripper;
  std::string variant;                    // a sweep's setting, "" = the base configuration
  pipeline::PipelineConfig pipeline;      // the planner's configuration for this row
};

struct GraspableOptions {
  int drops = 24;                  // lone drops per family (0 = no study: the graspable rate is not measured)
  double same_pose_deg = 15.0;     // rest poses whose up vectors are closer than this are one stable pose
  double drop_height_mm = 5.0;     // lowest point of the part above the floor when it is released
  double grid_mm = 2.0;            // spacing of the searched grasp positions on the part's image
  int orientations = 8;            // closing directions searched over the gripper's period (vacuum: 1)
  int max_judged = 64;             // grasps judged per stable pose before it counts as not graspable
  double floor_clearance_mm = 0.5; // fingertips stop this far above the floor in the search

  void validate(const std::string& source) const;
};

struct TrialConfig {
  std::uint64_t seed = 1;
  // Bin, part count, drop height, physics and sensor of every pile; pile.parts is set per row.
  datasets::DatasetConfig scene;
  std::vector<TrialRow> rows;
  PlannerSpec planner;
  JudgeOptions judge;
  int attempts = 100;          // per row, as in the paper
  int episode_attempts = 20;   // attempts on one pile before the next episode starts a fresh one
  int refill_below = 10;       // refill to scene.pile.count when fewer parts remain (0: only an empty bin)
  GraspableOptions graspable;
  // --dataset: episodes start from its scenes (episode e from scene e mod the scene count), with its
  // configuration (bin, parts, physics, sensor); rows are one per gripper.
  std::string dataset_dir;
  // --grasps (with --dataset): a static benchmark, no clearing: DIR/NNNNNN/grasps.json per scene,
  // its first `static_top` grasps each judged on the untouched scene.
  std::string grasps_dir;
  int static_top = 1;

  // Throws fge::Error naming the flag or key of the first nonsense value.
  void validate() const;
};

// The whole configuration as data (report.json's "config"): everything a result depends on.
nlohmann::json to_json(const TrialConfig& config);

// --- units of work ----------------------------------------------------------------------------

// One (family, gripper) pair whose graspable rate the rows share.
struct GraspableStudy {
  std::string family;
  std::vector<datasets::PartSpec> parts;
  std::string gripper_name;
  pipeline::GripperDescription gripper;
};
std::vector<GraspableStudy> graspable_studies(const TrialConfig& config);
// Index into graspable_studies(config) of row `row`.
int study_of_row(const TrialConfig& config, int row);

struct WorkUnit {
  enum class Kind { graspable, episode, scene } kind = Kind::episode;
  int index = 0;    // position in work_units(config)
  int study = -1;   // Kind::graspable: the study
  int row = -1;     // Kind::episode / scene: the row
  int episode = 0;  // Kind::episode: the episode of the row; Kind::scene: the dataset scene
  int attempts = 0; // Kind::episode: attempts in this episode
};
// Every unit, in canonical order: the graspable studies, then the rows' episodes (or, for a
// static benchmark, one unit per row and scene).
std::vector<WorkUnit> work_units(const TrialConfig& config);

// --shard I/N: the datasets' one shard type and parser.
using datasets::Shard;
using datasets::parse_shard;
// The units shard `shard` runs: those whose index is congruent to shard.index modulo shard.count.
std::vector<int> shard_units(int unit_count, Shard shard);

// --- results ----------------------------------------------------------------------------------

// One attempt of a bin-clearing episode (or one judged grasp of a static benchmark). Everything
// here is deterministic; times are kept apart in AttemptTiming.
struct AttemptRecord {
  int row = 0;
  int episode = 0;            // static benchmark: the dataset scene
  int attempt = 0;            // within the episode (static benchmark: the grasp's rank - 1)
  int parts_in_bin = 0;       // when the frame was taken
  int refilled = 0;           // parts added just before this attempt
  std::string outcome;        // single_pick | multiple_pick | fail | collision | no_grasp
  std::string reason;         // the judge's one line, or why there was no grasp
  int candidates = 0;         // candidate segments the planner saw
  // The planned grasp (when outcome != no_grasp).
  int x = 0, y = 0;
  double theta = 0, score = 0, depth_mm = 0, depth_below_surface_mm = 0;
  int target_model = -1;      // model (family index in the row's mix) of the part judged; -1 none
  int lifted = 0;             // parts taken out by this attempt
  int fell_out = 0;           // parts that left the bin while the rest re-settled
  AnalyticScores analytic;
};

struct AttemptTiming {
  double render_ms = 0, plan_ms = 0, judge_ms = 0, settle_ms = 0, total_ms = 0;
};

// One stable pose of a graspable study.
struct StablePoseRecord {
  int study = 0;
  int family = 0;             // index into the study's part mix
  int pose = 0;               // stable pose number within the family
  int drops = 0;              // drops that came to rest in it
  Eigen::Vector3d up_in_part = Eigen::Vector3d::UnitZ();  // the world's up in the part's frame
  bool graspable = false;
  int judged = 0;             // grasps judged before the verdict
  std::string reason;         // the successful grasp's outcome line, or the last failure's
  int x = 0, y = 0;           // the successful grasp (pixel, theta) when graspable
  double theta = 0;
};

struct UnitResult {
  WorkUnit unit;
  std::vector<AttemptRecord> attempts;
  std::vector<AttemptTiming> timing;  // parallel to attempts
  std::vector<StablePoseRecord> poses;
  double wall_ms = 0;                 // the whole unit
};

// One bin-clearing episode, attempt by attempt: what run_units runs for an episode unit, exposed
// for benchmarks and scripts. The first attempt starts from the episode's fresh pile (or dataset
// scene); every attempt refills when low, renders, plans, judges, takes out and re-settles.
class BinClearing {
 public:
  // `dataset`: the opened config.dataset_dir (required when it is set; kept by reference).
  // `worker` keeps parallel episodes' external-planner files apart (trials_planners.h).
  // `planner`: the planner to run (null = make_planner(config.planner, ...)). `config` is kept by
  // reference.
  BinClearing(const TrialConfig& config, int row, int episode, const datasets::Dataset* dataset = nullptr,
              int worker = 0, std::unique_ptr<TrialPlanner> planner = nullptr);
  ~BinClearing();
  BinClearing(const BinClearing&) = delete;
  BinClearing& operator=(const BinClearing&) = delete;

  // Runs the next attempt. Throws fge::Error for bad input (a failing external planner ...).
  AttemptRecord attempt(AttemptTiming* timing = nullptr);
  int attempts_done() const;
  // The parts in the bin now (world poses, mm).
  const std::vector<datasets::PlacedPart>& parts() const;
  // Replaces the pile (parts at rest inside the bin), e.g. to repeat an attempt on the same pile.
  void set_parts(std::vector<datasets::PlacedPart> parts);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Makes the planner of an episode of `row` on worker thread `worker` (a caller's own planner,
// e.g. one written in Python); it must be deterministic for the results to be.
using PlannerFactory = std::function<std::unique_ptr<TrialPlanner>(const TrialRow& row, int worker)>;

struct RunOptions {
  int threads = 1;  // units in parallel (0 = all cores); results never depend on it
  PlannerFactory planner_factory{};  // empty = make_planner(config.planner, row.gripper, row.pipeline, worker)
  // Called after every finished attempt or stable pose (from worker threads, one call at a time).
  std::function<void(int done, int total)> progress{};
};

// Runs `units` (indices into work_units(config)) and returns their results in the order given.
// Throws fge::Error for bad input (the first error of any unit).
std::vector<UnitResult> run_units(const TrialConfig& config, const std::vector<int>& units, const RunOptions& options = {});

// Steps counted by the progress callback for these units (attempts + drops per study).
int progress_steps(const TrialConfig& config, const std::vector<int>& units);

}  // namespace fge::analysis
