// records.json (the raw, deterministic results of trial units) and merging shards (report.h).

#include <algorithm>
#include <filesystem>
#include <set>

#include "fge/analysis/report.h"
#include "fge/core/error.h"
#include "fge/core/json.h"

namespace fge::analysis {
namespace {

using Json = nlohmann::json;

const char* kind_name(WorkUnit::Kind k) {
  switch (k) {
    case WorkUnit::Kind::graspable: return "graspable";
    case WorkUnit::Kind::episode: return "episode";
    case WorkUnit::Kind::scene: return "scene";
  }
  return "?";
}

std::optional<double> optional_number(json::ObjectReader& r, const char* key) {
  const Json* v = r.find(key);
  if (!v || v->is_null()) return std::nullopt;
  return json::to_number(*v, r.source(), r.path(key));
}

AnalyticScores analytic_from_json(const Json& j, const std::string& source, const std::string& path) {
  json::ObjectReader r(j, source, path);
  AnalyticScores a;
  a.force_closure_mu = optional_number(r, "force_closure_mu");
  a.antipodal_angle_deg = optional_number(r, "antipodal_angle_deg");
  r.read("empty_closing_region", a.empty_closing_region);
  r.read("closing_region_points", a.closing_region_points);
  a.seal_score = optional_number(r, "seal_score");
  a.wrench_score = optional_number(r, "wrench_score");
  r.read("analytic_success", a.analytic_success);
  r.finish();
  return a;
}

AttemptRecord attempt_from_json(const Json& j, const std::string& source, const std::string& path) {
  json::ObjectReader r(j, source, path);
  AttemptRecord a;
  r.require("row", a.row).require("episode", a.episode).require("attempt", a.attempt);
  r.require("parts_in_bin", a.parts_in_bin).require("refilled", a.refilled);
  r.require("outcome", a.outcome).require("reason", a.reason).require("candidates", a.candidates);
  const Json& pixel = r.at("pixel");
  json::to_numbers(pixel, source, r.path("pixel"), 2);
  a.x = json::to_int(pixel[0], source, r.path("pixel"));
  a.y = json::to_int(pixel[1], source, r.path("pixel"));
  r.require("theta_rad", a.theta).require("score", a.score).require("depth_mm", a.depth_mm);
  r.require("depth_below_surface_mm", a.depth_below_surface_mm);
  r.require("target_model", a.target_model).require("lifted", a.lifted).require("fell_out", a.fell_out);
  a.analytic = analytic_from_json(r.at("analytic"), source, r.path("analytic"));
  r.finish();
  static const std::set<std::string> outcomes = {"single_pick", "multiple_pick", "fail", "collision", "no_grasp"};
  if (!outcomes.contains(a.outcome)) throw Error(r.where("outcome"), "unknown outcome \"" + a.outcome + "\"");
  return a;
}

Json to_json(const StablePoseRecord& p) {
  return {{"study", p.study},
          {"family", p.family},
          {"pose", p.pose},
          {"drops", p.drops},
          {"up_in_part", {p.up_in_part.x(), p.up_in_part.y(), p.up_in_part.z()}},
          {"graspable", p.graspable},
          {"judged", p.judged},
          {"reason", p.reason},
          {"pixel", {p.x, p.y}},
          {"theta_rad", p.theta}};
}

StablePoseRecord pose_from_json(const Json& j, const std::string& source, const std::string& path) {
  json::ObjectReader r(j, source, path);
  StablePoseRecord p;
  r.require("study", p.study).require("family", p.family).require("pose", p.pose).require("drops", p.drops);
  const std::vector<double> up = json::to_numbers(r.at("up_in_part"), source, r.path("up_in_part"), 3);
  p.up_in_part = Eigen::Vector3d(up[0], up[1], up[2]);
  r.require("graspable", p.graspable).require("judged", p.judged).require("reason", p.reason);
  const Json& pixel = r.at("pixel");
  json::to_numbers(pixel, source, r.path("pixel"), 2);
  p.x = json::to_int(pixel[0], source, r.path("pixel"));
  p.y = json::to_int(pixel[1], source, r.path("pixel"));
  r.require("theta_rad", p.theta);
  r.finish();
  return p;
}

Json to_json(const WorkUnit& u) {
  return {{"index", u.index}, {"kind", kind_name(u.kind)}, {"study", u.study}, {"row", u.row},
          {"episode", u.episode}, {"attempts", u.attempts}};
}

WorkUnit unit_from_json(const Json& j, const std::string& source, const std::string& path) {
  json::ObjectReader r(j, source, path);
  WorkUnit u;
  r.require("index", u.index);
  r.choice("kind", u.kind,
           {{"graspable", WorkUnit::Kind::graspable}, {"episode", WorkUnit::Kind::episode}, {"scene", WorkUnit::Kind::scene}});
  if (!r.has("kind")) throw Error(r.where("kind"), "missing");
  r.require("study", u.study).require("row", u.row).require("episode", u.episode).require("attempts", u.attempts);
  r.finish();
  return u;
}

}  // namespace

Json to_json(const AttemptRecord& a) {
  return {{"row", a.row},
          {"episode", a.episode},
          {"attempt", a.attempt},
          {"parts_in_bin", a.parts_in_bin},
          {"refilled", a.refilled},
          {"outcome", a.outcome},
          {"reason", a.reason},
          {"candidates", a.candidates},
          {"pixel", {a.x, a.y}},
          {"theta_rad", a.theta},
          {"score", a.score},
          {"depth_mm", a.depth_mm},
          {"depth_below_surface_mm", a.depth_below_surface_mm},
          {"target_model", a.target_model},
          {"lifted", a.lifted},
          {"fell_out", a.fell_out},
          {"analytic", to_json(a.analytic)}};
}


nlohmann::json to_json(const TrialRecords& records) {
  Json units = Json::array();
  for (const UnitResult& u : records.units) {
    Json attempts = Json::array(), poses = Json::array();
    for (const auto& a : u.attempts) attempts.push_back(to_json(a));
    for (const auto& p : u.poses) poses.push_back(to_json(p));
    units.push_back({{"unit", to_json(u.unit)}, {"attempts", attempts}, {"poses", poses}});
  }
  return {{"fge_version", records.version},
          {"command", records.command},
          {"config", records.config},
          {"unit_count", records.unit_count},
          {"shard", {{"index", records.shard.index}, {"count", records.shard.count}}},
          {"units", units}};
}

TrialRecords records_from_json(const nlohmann::json& j, const std::string& source) {
  json::ObjectReader r(j, source);
  TrialRecords records;
  r.require("fge_version", records.version).require("command", records.command);
  records.config = r.at("config");
  r.require("unit_count", records.unit_count);
  {
    json::ObjectReader s(r.at("shard"), source, "shard");
    s.require("index", records.shard.index).require("count", records.shard.count);
    s.finish();
  }
  const Json& units = r.at("units");
  if (!units.is_array()) throw Error(r.where("units"), "must be an array");
  for (std::size_t i = 0; i < units.size(); ++i) {
    const std::string path = "units[" + std::to_string(i) + "]";
    json::ObjectReader u(units[i], source, path);
    UnitResult result;
    result.unit = unit_from_json(u.at("unit"), source, u.path("unit"));
    const Json& attempts = u.at("attempts");
    const Json& poses = u.at("poses");
    if (!attempts.is_array() || !poses.is_array()) throw Error(json::describe(source, path), "attempts and poses must be arrays");
    for (std::size_t k = 0; k < attempts.size(); ++k)
      result.attempts.push_back(attempt_from_json(attempts[k], source, u.path("attempts") + "[" + std::to_string(k) + "]"));
    for (std::size_t k = 0; k < poses.size(); ++k)
      result.poses.push_back(pose_from_json(poses[k], source, u.path("poses") + "[" + std::to_string(k) + "]"));
    u.finish();
    if (result.unit.index < 0 || result.unit.index >= records.unit_count)
      throw Error(json::describe(source, path), "unit index out of range");
    records.units.push_back(std::move(result));
  }
  r.finish();
  if (records.shard.count < 1 || records.shard.index < 0 || records.shard.index >= records.shard.count)
    throw Error(json::describe(source, "shard"), "must be I/N with 0 <= I < N");
  return records;
}

TrialRecords read_records(const std::string& directory, nlohmann::json* timing) {
  namespace fs = std::filesystem;
  const fs::path path = fs::path(directory) / "records.json";
  if (!fs::is_regular_file(path))
    throw Error(directory, "holds no records.json (not an `fge eval` output, or the run did not finish)");
  TrialRecords records = records_from_json(json::read_file(path.string()), path.string());
  if (timing) {
    const fs::path t = fs::path(directory) / "timing.json";
    *timing = fs::is_regular_file(t) ? json::read_file(t.string()) : Json();
  }
  return records;
}

TrialRecords merge_records(const std::vector<TrialRecords>& shards, const std::vector<std::string>& sources) {
  if (shards.empty()) throw Error("--merge", "no shard directories given");
  const TrialRecords& first = shards.front();
  const int count = first.shard.count;
  std::vector<int> seen(count, -1);
  for (std::size_t i = 0; i < shards.size(); ++i) {
    const TrialRecords& s = shards[i];
    const std::string& where = sources.at(i);
    if (s.version != first.version)
      throw Error(where, "made by fge " + s.version + ", " + sources[0] + " by fge " + first.version);
    if (s.config != first.config) throw Error(where, "has another configuration than " + sources[0]);
    if (s.command != first.command)
      throw Error(where, "was made by another command (\"" + s.command + "\") than " + sources[0] + " (\"" + first.command + "\")");
    if (s.unit_count != first.unit_count) throw Error(where, "has another number of units than " + sources[0]);
    if (s.shard.count != count)
      throw Error(where, "is shard " + std::to_string(s.shard.index) + "/" + std::to_string(s.shard.count) + " of another split than " +
                             sources[0] + " (/" + std::to_string(count) + ")");
    if (seen[s.shard.index] >= 0)
      throw Error(where, "is shard " + std::to_string(s.shard.index) + "/" + std::to_string(count) + ", as is " +
                             sources[seen[s.shard.index]]);
    seen[s.shard.index] = static_cast<int>(i);
  }
  for (int k = 0; k < count; ++k)
    if (seen[k] < 0) throw Error("--merge", "shard " + std::to_string(k) + "/" + std::to_string(count) + " is missing");

  TrialRecords merged = first;
  merged.shard = {0, 1};
  merged.units.clear();
  for (const auto& s : shards) merged.units.insert(merged.units.end(), s.units.begin(), s.units.end());
  std::sort(merged.units.begin(), merged.units.end(),
            [](const UnitResult& a, const UnitResult& b) { return a.unit.index < b.unit.index; });
  for (int u = 0; u < static_cast<int>(merged.units.size()); ++u)
    if (merged.units[u].unit.index != u)
      throw Error("--merge", "unit " + std::to_string(u) + " of " + std::to_string(merged.unit_count) +
                                 " is missing or appears twice in the shards");
  if (static_cast<int>(merged.units.size()) != merged.unit_count)
    throw Error("--merge", "the shards hold " + std::to_string(merged.units.size()) + " units, the run has " +
                               std::to_string(merged.unit_count));
  return merged;
}

}  // namespace fge::analysis
