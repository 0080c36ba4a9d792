// Table I from trial records, and the report files (report.h).

#include "fge/analysis/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/core/stats.h"
#include "report_internal.h"

namespace fge::analysis {

using Json = nlohmann::json;

const std::vector<PaperRow>& paper_table_i() {
  // Domae et al., "Fast Graspability Evaluation on Single Depth Maps for Bin Picking with General
  // Grippers", ICRA 2014, Table I: 100 pick-and-place attempts per object and gripper.
  static const std::vector<PaperRow> rows = {
      {"(a)", "2-finger", 100, 95, 1, 95, 96}, {"(a)", "vacuum", 100, 89, 0, 89, 89},
      {"(b)", "2-finger", 100, 87, 8, 87, 95}, {"(b)", "vacuum", 0, 0, 0, std::nullopt, std::nullopt},
      {"(c)", "2-finger", 100, 78, 12, 78, 90}, {"(c)", "vacuum", 40, 31, 6, 75, 92},
      {"(d)", "2-finger", 100, 79, 6, 79, 85}, {"(d)", "vacuum", 100, 79, 2, 79, 81},
      {"(e)", "2-finger", 100, 67, 5, 67, 72}, {"(e)", "vacuum", 100, 92, 4, 92, 96},
  };
  return rows;
}

namespace detail {

std::string fixed(double v, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

std::string rate_text(const std::optional<double>& v) { return v ? fixed(*v, 1) : std::string("-"); }

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(path.string(), "cannot write");
  out << text;
  if (!out) throw Error(path.string(), "error while writing");
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

RowNames row_names(const Json& config, int row) {
  const Json& r = config.at("rows").at(row);
  return {r.at("family").get<std::string>(), r.at("gripper_name").get<std::string>(), r.at("variant").get<std::string>()};
}

std::vector<SweepGroup> sweep_groups(const TrialRecords& records, const std::vector<TableRow>& rows) {
  std::vector<SweepGroup> groups;
  for (int r = 0; r < static_cast<int>(rows.size()); ++r) {
    auto it = std::find_if(groups.begin(), groups.end(), [&](const SweepGroup& g) {
      return g.family == rows[r].family && g.gripper == rows[r].gripper;
    });
    if (it == groups.end()) {
      groups.push_back({rows[r].family, rows[r].gripper, {}});
      it = groups.end() - 1;
    }
    it->rows.push_back(r);
  }
  return groups;
}

}  // namespace detail

using namespace detail;

std::vector<TableRow> table_rows(const TrialRecords& records) {
  const Json& config = records.config;
  const int row_count = static_cast<int>(config.at("rows").size());
  std::vector<TableRow> rows(row_count);
  // Graspable studies: one per distinct (family, gripper), in row order (trials.cpp graspable_studies).
  std::vector<std::pair<std::string, std::string>> studies;
  std::vector<int> study_of(row_count);
  for (int r = 0; r < row_count; ++r) {
    const RowNames n = row_names(config, r);
    rows[r].family = n.family, rows[r].gripper = n.gripper, rows[r].variant = n.variant;
    const auto key = std::make_pair(n.family, n.gripper);
    auto it = std::find(studies.begin(), studies.end(), key);
    if (it == studies.end()) it = studies.insert(studies.end(), key);
    study_of[r] = static_cast<int>(it - studies.begin());
  }
  // Per study and family: stable poses and graspable ones.
  std::vector<std::map<int, std::pair<int, int>>> poses(studies.size());
  bool any_study = false;
  for (const UnitResult& u : records.units) {
    if (u.unit.kind == WorkUnit::Kind::graspable) {
      any_study = true;
      for (const StablePoseRecord& p : u.poses) {
        auto& [all, graspable] = poses.at(u.unit.study)[p.family];
        ++all;
        graspable += p.graspable ? 1 : 0;
      }
      continue;
    }
    TableRow& row = rows.at(u.unit.row);
    for (const AttemptRecord& a : u.attempts) {
      ++row.attempts;
      if (a.outcome == "single_pick") ++row.single;
      else if (a.outcome == "multiple_pick") ++row.multiple;
      else if (a.outcome == "fail") ++row.fail;
      else if (a.outcome == "collision") ++row.collision;
      else ++row.no_grasp;
      row.fell_out += a.fell_out;
      if (a.outcome == "single_pick" || a.outcome == "multiple_pick" || a.outcome == "fail")
        row.agreement.add(a.outcome != "fail", a.analytic);
    }
  }
  for (int r = 0; r < row_count; ++r) {
    TableRow& row = rows[r];
    if (row.attempts > 0) {
      row.grasping_rate = 100.0 * row.single / row.attempts;
      row.multiple_rate = 100.0 * row.multiple / row.attempts;
    }
    if (!any_study) continue;
    // A mix's graspable rate: its families' rates weighted as the mix weights them.
    const Json& parts = config.at("rows").at(r).at("parts");
    double weighted = 0, weights = 0;
    for (const auto& [family, counts] : poses[study_of[r]]) {
      row.stable_poses += counts.first;
      row.graspable_poses += counts.second;
      const double w = parts.at(family).value("weight", 1.0);
      weighted += w * (counts.first ? 100.0 * counts.second / counts.first : 0.0);
      weights += w;
    }
    row.graspable_rate = weights > 0 ? weighted / weights : 0.0;
    if (*row.graspable_rate > 0) {
      row.success_rate = 100.0 * row.grasping_rate / *row.graspable_rate;
      row.success_rate_multiple = 100.0 * (row.grasping_rate + row.multiple_rate) / *row.graspable_rate;
    }
  }
  return rows;
}

namespace {

bool has_variants(const std::vector<TableRow>& rows) {
  return std::any_of(rows.begin(), rows.end(), [](const TableRow& r) { return !r.variant.empty(); });
}

// The paper's average: per gripper (and setting) the mean success over the objects that have one,
// overall the mean of the gripper averages.
std::string averages_text(const std::vector<TableRow>& rows) {
  std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> by;
  std::vector<std::string> order;
  for (const TableRow& r : rows) {
    if (!r.success_rate) continue;
    const std::string key = r.gripper + (r.variant.empty() ? "" : " [" + r.variant + "]");
    if (!by.contains(key)) order.push_back(key);
    by[key].first.push_back(*r.success_rate);
    by[key].second.push_back(*r.success_rate_multiple);
  }
  if (order.empty()) return "";
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / v.size();
  };
  std::ostringstream out;
  out << "Average success rate (multiple), as the paper averages it:";
  std::vector<double> all, all_multiple;
  for (const auto& key : order) {
    const double a = mean(by[key].first), b = mean(by[key].second);
    all.push_back(a), all_multiple.push_back(b);
    out << " " << key << " " << fixed(a, 2) << " % (" << fixed(b, 2) << " %);";
  }
  out << " overall " << fixed(mean(all), 2) << " % (" << fixed(mean(all_multiple), 2)
      << " %). The paper: 2-finger 81.2 % (87.6 %), vacuum 83.75 % (89.5 %), overall 82.47 % (88.55 %).\n";
  return out.str();
}

std::string setting_line(const Json& c) {
  const Json& pile = c.at("scene").at("pile");
  const Json& bin = pile.at("bin");
  std::ostringstream out;
  out << "- Piles: " << pile.at("count").get<int>() << " parts dropped by physics into a "
      << bin.at("inner_length_mm").get<double>() << " x " << bin.at("inner_width_mm").get<double>() << " x "
      << bin.at("wall_height_mm").get<double>() << " mm bin; " << c.at("attempts").get<int>()
      << " attempts per row in episodes of " << c.at("episode_attempts").get<int>()
      << " (each from a fresh pile), the bin topped up to the full count when fewer than "
      << std::max(1, c.at("refill_below").get<int>()) << " parts remain.\n";
  out << "- Planner: " << c.at("planner").at("name").get<std::string>();
  if (!c.at("planner").at("command").get<std::string>().empty())
    out << " (`" << c.at("planner").at("command").get<std::string>() << "`)";
  if (!c.at("dataset").get<std::string>().empty()) out << "; piles from dataset `" << c.at("dataset").get<std::string>() << "`";
  if (!c.at("grasps").get<std::string>().empty())
    out << "; static benchmark of the grasps in `" << c.at("grasps").get<std::string>() << "` (first "
        << c.at("static_top").get<int>() << " per scene, no clearing)";
  out << "; seed " << c.at("seed").get<std::uint64_t>() << ".\n";
  const Json& g = c.at("graspable");
  if (g.at("drops").get<int>() > 0)
    out << "- Graspable rate: " << g.at("drops").get<int>()
        << " drops of the lone part onto the bin floor from uniformly random orientations; rest poses whose up "
           "directions lie within "
        << g.at("same_pose_deg").get<double>() << " degrees are one stable pose; a stable pose is graspable when one of "
        << "the first " << g.at("max_judged").get<int>() << " grasps judged (the part's visible pixels every "
        << g.at("grid_mm").get<double>() << " mm, nearest its centre of mass first, x " << g.at("orientations").get<int>()
        << " closing directions (vacuum: 1), fingertips at most the gripper's depth below the surface and "
        << g.at("floor_clearance_mm").get<double>() << " mm above the floor) is a pick.\n";
  else
    out << "- Graspable rate: not measured (--graspable-drops 0), so no success rate.\n";
  return out.str();
}

std::string report_markdown(const TrialRecords& records, const std::vector<TableRow>& rows) {
  const bool variants = has_variants(rows);
  std::ostringstream md;
  md << "# Bin-clearing trials in the form of Table I\n\n";
  md << "Made by fge " << records.version << ": `" << records.command << "`\n\n";
  md << setting_line(records.config);
  md << "- The whole configuration is `config` in report.json; every attempt is in attempts.csv, every stable pose in "
        "poses.csv; wall-clock times and the command lines as typed are in timing.md.\n\n";
  md << "| object | gripper |" << (variants ? " setting |" : "")
     << " graspable rate | grasping rate (multiple) | success rate (multiple) | attempts |\n";
  md << "|---|---|" << (variants ? "---|" : "") << "---:|---:|---:|---:|\n";
  for (const TableRow& r : rows) {
    md << "| " << r.family << " | " << r.gripper << " |" << (variants ? " " + r.variant + " |" : "") << " "
       << rate_text(r.graspable_rate) << " | " << fixed(r.grasping_rate, 1) << " (" << fixed(r.multiple_rate, 1) << ") | "
       << rate_text(r.success_rate) << (r.success_rate ? " (" + rate_text(r.success_rate_multiple) + ")" : "") << " | "
       << r.attempts << " |\n";
  }
  md << "\n" << averages_text(rows);
  md << "\nRates in %. Graspable rate: stable poses of the lone part for which a successful grasp exists, over all its "
        "stable poses. Grasping rate: attempts that picked the target part alone; (multiple): attempts that picked "
        "several parts at once. Success rate: 100 x grasping rate / graspable rate; (multiple): the same counting "
        "multiple picks as successes; \"-\" where the graspable rate is 0. A frame on which the planner found no grasp "
        "is a failed attempt (the paper's rule).\n\n";

  md << "## Outcomes\n\n| object | gripper |" << (variants ? " setting |" : "")
     << " single | multiple | fail | collision | no grasp | fell out | analytic agrees |\n|---|---|"
     << (variants ? "---|" : "") << "---:|---:|---:|---:|---:|---:|---:|\n";
  for (const TableRow& r : rows) {
    md << "| " << r.family << " | " << r.gripper << " |" << (variants ? " " + r.variant + " |" : "") << " " << r.single
       << " | " << r.multiple << " | " << r.fail << " | " << r.collision << " | " << r.no_grasp << " | " << r.fell_out
       << " | "
       << (r.agreement.combined.total() ? fixed(100.0 * *r.agreement.combined.agreement(), 1) + " % of " +
                                              std::to_string(r.agreement.combined.total())
                                        : std::string("-"))
       << " |\n";
  }
  md << "\n\"analytic agrees\": among the attempts that reached physics (picks and fails), the share where the analytic "
        "verdict (two-finger: GraspNet-1Billion force closure at the judge's friction and a non-empty closing "
        "region; vacuum: SuctionNet-1Billion seal and wrench scores above 0) matches the physics outcome.\n\n";

  md << "## Stable poses (graspable study)\n\n| object | gripper | stable poses | graspable |\n|---|---|---:|---:|\n";
  std::vector<std::pair<std::string, std::string>> shown;
  for (const TableRow& r : rows) {
    const auto key = std::make_pair(r.family, r.gripper);
    if (std::find(shown.begin(), shown.end(), key) != shown.end()) continue;
    shown.push_back(key);
    md << "| " << r.family << " | " << r.gripper << " | " << r.stable_poses << " | " << r.graspable_poses << " |\n";
  }
  md << "\n## The paper's Table I (real robot, Domae et al. 2014)\n\n"
        "| object | gripper | graspable rate | grasping rate (multiple) | success rate (multiple) |\n|---|---|---:|---:|---:|\n";
  for (const PaperRow& p : paper_table_i()) {
    md << "| " << p.object << " | " << p.gripper << " | " << p.graspable << " | " << p.grasping << " (" << p.multiple
       << ") | " << (p.success ? std::to_string(*p.success) + " (" + std::to_string(*p.success_multiple) + ")" : "-")
       << " |\n";
  }
  return md.str();
}

long long agreeing(const AgreementCounts& c) { return c.both_success + c.both_fail; }

std::string report_csv(const std::vector<TableRow>& rows) {
  std::ostringstream csv;
  csv << "family,gripper,variant,attempts,graspable_rate,grasping_rate,multiple_rate,success_rate,success_rate_multiple,"
         "single,multiple,fail,collision,no_grasp,fell_out,stable_poses,graspable_poses,analytic_judged,analytic_agree\n";
  auto opt = [](const std::optional<double>& v) { return v ? fixed(*v, 4) : std::string(); };
  for (const TableRow& r : rows)
    csv << csv_field(r.family) << "," << csv_field(r.gripper) << "," << csv_field(r.variant) << "," << r.attempts << ","
        << opt(r.graspable_rate) << "," << fixed(r.grasping_rate, 4) << "," << fixed(r.multiple_rate, 4) << ","
        << opt(r.success_rate) << "," << opt(r.success_rate_multiple) << "," << r.single << "," << r.multiple << ","
        << r.fail << "," << r.collision << "," << r.no_grasp << "," << r.fell_out << "," << r.stable_poses << ","
        << r.graspable_poses << "," << r.agreement.combined.total() << "," << agreeing(r.agreement.combined) << "\n";
  return csv.str();
}

Json rows_json(const std::vector<TableRow>& rows) {
  Json out = Json::array();
  for (const TableRow& r : rows)
    out.push_back({{"family", r.family},
                   {"gripper", r.gripper},
                   {"variant", r.variant},
                   {"attempts", r.attempts},
                   {"graspable_rate", json::or_null(r.graspable_rate)},
                   {"grasping_rate", r.grasping_rate},
                   {"multiple_rate", r.multiple_rate},
                   {"success_rate", json::or_null(r.success_rate)},
                   {"success_rate_multiple", json::or_null(r.success_rate_multiple)},
                   {"outcomes",
                    {{"single_pick", r.single},
                     {"multiple_pick", r.multiple},
                     {"fail", r.fail},
                     {"collision", r.collision},
                     {"no_grasp", r.no_grasp}}},
                   {"fell_out", r.fell_out},
                   {"stable_poses", r.stable_poses},
                   {"graspable_poses", r.graspable_poses},
                   {"analytic_judged", r.agreement.combined.total()},
                   {"analytic_agree", agreeing(r.agreement.combined)}});
  return out;
}

std::string attempts_csv(const TrialRecords& records) {
  std::ostringstream csv;
  csv << "family,gripper,variant,episode,attempt,parts_in_bin,refilled,outcome,lifted,fell_out,target_model,candidates,x,"
         "y,theta_rad,score,depth_mm,depth_below_surface_mm,force_closure_mu,seal_score,wrench_score,analytic_success,reason\n";
  auto opt = [](const std::optional<double>& v) { return v ? fixed(*v, 4) : std::string(); };
  for (const UnitResult& u : records.units)
    for (const AttemptRecord& a : u.attempts) {
      const RowNames n = row_names(records.config, a.row);
      csv << csv_field(n.family) << "," << csv_field(n.gripper) << "," << csv_field(n.variant) << "," << a.episode << ","
          << a.attempt << "," << a.parts_in_bin << "," << a.refilled << "," << a.outcome << "," << a.lifted << ","
          << a.fell_out << "," << a.target_model << "," << a.candidates << "," << a.x << "," << a.y << ","
          << fixed(a.theta, 6) << "," << fixed(a.score, 6) << "," << fixed(a.depth_mm, 3) << ","
          << fixed(a.depth_below_surface_mm, 3) << "," << opt(a.analytic.force_closure_mu) << ","
          << opt(a.analytic.seal_score) << "," << opt(a.analytic.wrench_score) << ","
          << (a.analytic.analytic_success ? 1 : 0) << "," << csv_field(a.reason) << "\n";
    }
  return csv.str();
}

std::string poses_csv(const TrialRecords& records) {
  const Json& rows = records.config.at("rows");
  // Study s's names: the first row with its (family, gripper).
  std::vector<std::pair<std::string, std::string>> studies;
  for (const Json& r : rows) {
    const auto key = std::make_pair(r.at("family").get<std::string>(), r.at("gripper_name").get<std::string>());
    if (std::find(studies.begin(), studies.end(), key) == studies.end()) studies.push_back(key);
  }
  std::ostringstream csv;
  csv << "family,gripper,part,pose,drops,up_x,up_y,up_z,graspable,judged,x,y,theta_rad,reason\n";
  for (const UnitResult& u : records.units)
    for (const StablePoseRecord& p : u.poses) {
      const auto& [family, gripper] = studies.at(p.study);
      csv << csv_field(family) << "," << csv_field(gripper) << "," << p.family << "," << p.pose << "," << p.drops << ","
          << fixed(p.up_in_part.x(), 4) << "," << fixed(p.up_in_part.y(), 4) << "," << fixed(p.up_in_part.z(), 4) << ","
          << (p.graspable ? 1 : 0) << "," << p.judged << "," << p.x << "," << p.y << "," << fixed(p.theta, 6) << ","
          << csv_field(p.reason) << "\n";
    }
  return csv.str();
}

}  // namespace

void write_report(const TrialRecords& records, const std::string& directory) {
  namespace fs = std::filesystem;
  const fs::path dir(directory);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw Error(directory, "cannot create the output directory");
  write_text(dir / "records.json", json::dump(to_json(records)));
  if (records.shard.count > 1) return;
  if (static_cast<int>(records.units.size()) != records.unit_count)
    throw Error(directory, "a report needs every unit's results (" + std::to_string(records.units.size()) + " of " +
                               std::to_string(records.unit_count) + ")");
  const std::vector<TableRow> rows = table_rows(records);
  write_text(dir / "report.md", report_markdown(records, rows));
  write_text(dir / "report.csv", report_csv(rows));
  Json report = {{"fge_version", records.version},
                 {"command", records.command},
                 {"definitions",
                  {{"graspable_rate", "% of the lone part's stable poses for which a successful grasp exists"},
                   {"grasping_rate", "% of attempts that picked the target part alone"},
                   {"multiple_rate", "% of attempts that picked several parts at once"},
                   {"success_rate", "100 * grasping_rate / graspable_rate (null when the graspable rate is 0)"},
                   {"success_rate_multiple", "100 * (grasping_rate + multiple_rate) / graspable_rate"}}},
                 {"rows", rows_json(rows)},
                 {"config", records.config}};
  write_text(dir / "report.json", json::dump(report));
  write_text(dir / "attempts.csv", attempts_csv(records));
  write_text(dir / "poses.csv", poses_csv(records));
  write_bar_chart(rows, (dir / "report.png").string());
  if (has_variants(rows)) write_sweep(records, rows, directory);
}

}  // namespace fge::analysis
