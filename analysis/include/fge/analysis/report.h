#pragma once
// The trial report in the form of the paper's Table I (Domae et al., ICRA 2014), per part family
// and gripper (and sweep setting):
//   graspable rate          % of the part's stable poses for which a successful grasp exists
//                           (measured by the graspable study, trials.h)
//   grasping rate (multiple) % of attempts that picked the target alone; in parentheses, % of
//                           attempts that picked several parts at once
//   success rate (multiple) 100 x grasping rate / graspable rate; in parentheses the same with
//                           multiple picks counted as successes ("-" when the graspable rate is 0)
//
// Files (write_report): report.md, report.csv, report.json, report.png (bar chart), attempts.csv
// (every attempt), poses.csv (every stable pose), records.json (the raw results, what merging
// reads). All of them are a pure function of the configuration and the unit results: the same seed
// and configuration give the same bytes whatever the thread count or shard split. Wall-clock
// times live apart, in timing.json and timing.md (write_timing), with the command lines as typed.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fge/analysis/judge_metrics.h"
#include "fge/analysis/trials.h"

namespace fge::analysis {

struct TableRow {
  std::string family, gripper, variant;
  int attempts = 0;
  int single = 0, multiple = 0, fail = 0, collision = 0, no_grasp = 0;
  int fell_out = 0;                  // parts that left the bin while re-settling
  int stable_poses = 0, graspable_poses = 0;
  std::optional<double> graspable_rate;  // %, nullopt when no graspable study ran
  double grasping_rate = 0;          // % single picks
  double multiple_rate = 0;          // % multiple picks
  std::optional<double> success_rate;           // 100 * grasping / graspable
  std::optional<double> success_rate_multiple;  // 100 * (grasping + multiple) / graspable
  // Physics outcome against the analytic metrics, over the attempts that reached physics (picks
  // and fails; a collision never does).
  AnalyticAgreement agreement;
};

// Everything a report is made of. `config` is to_json(TrialConfig); `command` the command line
// without the flags that cannot change a result (--threads, --shard, --out, --merge).
struct TrialRecords {
  std::string version{};
  std::string command{};
  nlohmann::json config{};
  int unit_count = 0;                 // units of the whole run (all shards)
  Shard shard{};                      // which shard these are ({0, 1}: all of them)
  std::vector<UnitResult> units{};    // sorted by unit index
};

// One attempt as records.json holds it (its analytic scores: to_json in judge.h).
nlohmann::json to_json(const AttemptRecord& attempt);

// The deterministic raw results (records.json) and back. Throws fge::Error naming `source`.
nlohmann::json to_json(const TrialRecords& records);
TrialRecords records_from_json(const nlohmann::json& j, const std::string& source);
// Reads DIR/records.json (and DIR/timing.json when present, into `timing`).
TrialRecords read_records(const std::string& directory, nlohmann::json* timing = nullptr);

// Puts a timing.json's per-unit times (timing_json's "units") into the matching units of
// `records` (by unit index). Throws fge::Error naming `source` for a malformed file.
void attach_timing(TrialRecords& records, const nlohmann::json& timing, const std::string& source);

// Shards of one run into the whole: same version, command, configuration and unit count, every
// shard index of the same split exactly once. Throws fge::Error naming the offending directory.
TrialRecords merge_records(const std::vector<TrialRecords>& shards, const std::vector<std::string>& sources);

// Table I rows from the records (all shards: unit results for every unit).
std::vector<TableRow> table_rows(const TrialRecords& records);

// Writes report.md, report.csv, report.json, report.png, attempts.csv, poses.csv, records.json
// (and sweep.md, sweep.csv, sweep.png when the rows carry sweep variants) into `directory`.
// A shard's records (shard.count > 1) get records.json only: a report needs every unit.
void write_report(const TrialRecords& records, const std::string& directory);

// timing.json and timing.md: per row, the pipeline time per attempt and attempts per second of
// one core, with render / judge / re-settle times, plus the command lines and wall time of each
// run that contributed (`runs`: [{command, threads, shard, wall_s}, ...]).
nlohmann::json timing_json(const TrialRecords& records, const nlohmann::json& runs);
void write_timing(const nlohmann::json& timing, const std::string& directory);

// The paper's Table I (real robot, 100 attempts per object and gripper), for comparison.
struct PaperRow {
  const char* object;   // (a) .. (e)
  const char* gripper;  // "2-finger" | "vacuum"
  int graspable, grasping, multiple;
  std::optional<int> success, success_multiple;
};
const std::vector<PaperRow>& paper_table_i();

}  // namespace fge::analysis
