// Table I from trial records (analysis/report.h): the paper's definitions, records.json round
// trips, merging shards and its refusals, on hand-made records (no physics needed).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "fge/analysis/report.h"
#include "fge/core/error.h"

namespace fge::analysis {
namespace {

namespace fs = std::filesystem;

nlohmann::json two_row_config() {
  auto row = [](const char* family, const char* gripper) {
    return nlohmann::json{{"family", family},
                          {"parts", {{{"kind", family}, {"weight", 1.0}}}},
                          {"gripper_name", gripper},
                          {"variant", ""}};
  };
  nlohmann::json c = {{"rows", {row("coil", "two_finger"), row("coil", "vacuum")}},
                      {"seed", 1},
                      {"attempts", 100},
                      {"episode_attempts", 50},
                      {"refill_below", 10},
                      {"planner", {{"name", "fge"}, {"command", ""}}},
                      {"dataset", ""},
                      {"grasps", ""},
                      {"static_top", 1},
                      {"graspable", {{"drops", 10}, {"same_pose_deg", 15.0}, {"grid_mm", 2.0}, {"orientations", 8},
                                     {"max_judged", 64}, {"floor_clearance_mm", 0.5}}}};
  c["scene"]["pile"] = {{"count", 30}, {"bin", {{"inner_length_mm", 160.0}, {"inner_width_mm", 120.0}, {"wall_height_mm", 50.0}}}};
  return c;
}

AttemptRecord attempt(int row, int episode, int a, const char* outcome, bool analytic) {
  AttemptRecord r;
  r.row = row, r.episode = episode, r.attempt = a, r.outcome = outcome;
  r.analytic.analytic_success = analytic;
  r.lifted = std::string(outcome) == "multiple_pick" ? 2 : std::string(outcome) == "single_pick" ? 1 : 0;
  return r;
}

// Row 0: 31 single, 6 multiple, 63 fails of 100 attempts; graspable in 4 of 10 stable poses (the
// paper's row (c), vacuum: 40 %, 31 (6) -> 77.5 (92.5)). Row 1: graspable 0 -> success "-".
TrialRecords paper_like_records() {
  TrialRecords rec;
  rec.version = "test";
  rec.command = "fge eval --test";
  rec.config = two_row_config();
  rec.unit_count = 6;
  UnitResult s0, s1;
  s0.unit = {WorkUnit::Kind::graspable, 0, 0, -1, 0, 0};
  s1.unit = {WorkUnit::Kind::graspable, 1, 1, -1, 0, 0};
  for (int p = 0; p < 10; ++p) {
    StablePoseRecord pose;
    pose.study = 0, pose.pose = p, pose.drops = 1, pose.graspable = p < 4;
    s0.poses.push_back(pose);
    pose.study = 1, pose.graspable = false;
    s1.poses.push_back(pose);
  }
  rec.units = {s0, s1};
  for (int row = 0; row < 2; ++row)
    for (int e = 0; e < 2; ++e) {
      UnitResult u;
      u.unit = {WorkUnit::Kind::episode, 2 + row * 2 + e, -1, row, e, 50};
      for (int a = 0; a < 50; ++a) {
        const int k = e * 50 + a;
        const char* outcome = row == 1 ? "no_grasp" : k < 31 ? "single_pick" : k < 37 ? "multiple_pick" : k < 90 ? "fail" : "collision";
        u.attempts.push_back(attempt(row, e, a, outcome, k < 40));
        u.timing.push_back({1, 2, 3, 4, 10});
      }
      rec.units.push_back(u);
    }
  return rec;
}

TEST(TrialReport, Rates_are_the_papers) {
  const std::vector<TableRow> rows = table_rows(paper_like_records());
  ASSERT_EQ(rows.size(), 2u);
  const TableRow& c = rows[0];
  EXPECT_EQ(c.attempts, 100);
  EXPECT_EQ(c.single, 31);
  EXPECT_EQ(c.multiple, 6);
  EXPECT_EQ(c.fail, 53);
  EXPECT_EQ(c.collision, 10);
  EXPECT_DOUBLE_EQ(*c.graspable_rate, 40.0);
  EXPECT_DOUBLE_EQ(c.grasping_rate, 31.0);
  EXPECT_DOUBLE_EQ(c.multiple_rate, 6.0);
  EXPECT_DOUBLE_EQ(*c.success_rate, 77.5);
  EXPECT_DOUBLE_EQ(*c.success_rate_multiple, 92.5);
  // Analytic agreement over picks and fails (not collisions): picks k < 37 agree when k < 40 (37),
  // fails 37 <= k < 90 agree when k >= 40 (50).
  EXPECT_EQ(c.agreement.combined.total(), 90);
  EXPECT_EQ(c.agreement.combined.both_success, 37);
  EXPECT_EQ(c.agreement.combined.both_fail, 50);
  const TableRow& v = rows[1];
  EXPECT_EQ(v.no_grasp, 100);
  EXPECT_DOUBLE_EQ(*v.graspable_rate, 0.0);
  EXPECT_FALSE(v.success_rate);
}

TEST(TrialReport, Without_a_study_there_is_no_success_rate) {
  TrialRecords rec = paper_like_records();
  rec.units.erase(rec.units.begin(), rec.units.begin() + 2);
  const std::vector<TableRow> rows = table_rows(rec);
  EXPECT_FALSE(rows[0].graspable_rate);
  EXPECT_FALSE(rows[0].success_rate);
  EXPECT_DOUBLE_EQ(rows[0].grasping_rate, 31.0);
}

TEST(TrialReport, Records_round_trip_exactly) {
  TrialRecords rec = paper_like_records();
  rec.units[2].attempts[0].theta = 0.1 + 0.2;  // a double without a short decimal form
  rec.units[2].attempts[0].analytic.force_closure_mu = 0.4;
  rec.units[2].attempts[0].reason = "finger 2 hits part 7, \"during\" the approach";
  const nlohmann::json j = to_json(rec);
  const TrialRecords back = records_from_json(nlohmann::json::parse(j.dump(2)), "records.json");
  EXPECT_EQ(to_json(back).dump(2), j.dump(2));
  EXPECT_EQ(back.units[2].attempts[0].theta, 0.1 + 0.2);
  nlohmann::json bad = j;
  bad["units"][2]["attempts"][0]["outcome"] = "teleported";
  EXPECT_THROW(records_from_json(bad, "records.json"), Error);
  bad = j;
  bad["units"][2]["attempts"][0]["speed"] = 1;
  EXPECT_THROW(records_from_json(bad, "records.json"), Error);
}

std::vector<TrialRecords> split(const TrialRecords& all, int n) {
  std::vector<TrialRecords> shards(n, all);
  for (int k = 0; k < n; ++k) {
    shards[k].shard = {k, n};
    shards[k].units.clear();
    for (const auto& u : all.units)
      if (u.unit.index % n == k) shards[k].units.push_back(u);
  }
  return shards;
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(TrialReport, Merged_shards_write_the_same_files) {
  const fs::path dir = fs::temp_directory_path() / ("fge_trials_report_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const TrialRecords all = paper_like_records();
  write_report(all, (dir / "one").string());
  const auto shards = split(all, 3);
  write_report(shards[1], (dir / "shard1").string());
  EXPECT_TRUE(fs::exists(dir / "shard1" / "records.json"));
  EXPECT_FALSE(fs::exists(dir / "shard1" / "report.md"));  // a shard alone makes no report
  const TrialRecords back = read_records((dir / "shard1").string());
  EXPECT_EQ(to_json(back).dump(), to_json(shards[1]).dump());
  write_report(merge_records({shards[2], shards[0], back}, {"s2", "s0", "s1"}), (dir / "merged").string());
  for (const char* f : {"report.md", "report.csv", "report.json", "report.png", "attempts.csv", "poses.csv", "records.json"})
    EXPECT_EQ(read(dir / "one" / f), read(dir / "merged" / f)) << f;
  EXPECT_NE(read(dir / "one" / "report.md").find("77.5 (92.5)"), std::string::npos) << read(dir / "one" / "report.md");
  fs::remove_all(dir);
}

TEST(TrialReport, Merge_refuses_what_does_not_fit) {
  const TrialRecords all = paper_like_records();
  auto shards = split(all, 3);
  auto error_of = [](const std::vector<TrialRecords>& s) {
    try {
      std::vector<std::string> names;
      for (std::size_t i = 0; i < s.size(); ++i) names.push_back("dir" + std::to_string(i));
      merge_records(s, names);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of({shards[0], shards[1]}).find("shard 2/3 is missing"), std::string::npos);
  EXPECT_NE(error_of({shards[0], shards[1], shards[1]}).find("as is"), std::string::npos);
  auto other = shards;
  other[2].config["seed"] = 2;
  EXPECT_NE(error_of(other).find("another configuration"), std::string::npos);
  other = shards;
  other[1].version = "9.9";
  EXPECT_NE(error_of(other).find("fge 9.9"), std::string::npos);
  auto four = split(all, 4);
  EXPECT_NE(error_of({shards[0], shards[1], four[2]}).find("another split"), std::string::npos);
  EXPECT_NE(error_of({}).find("no shard"), std::string::npos);
}

}  // namespace
}  // namespace fge::analysis
