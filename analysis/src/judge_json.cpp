// The judge's results as JSON, for the files commands write (records.json, fge demo's grasps.json).

#include <nlohmann/json.hpp>

#include "fge/analysis/judge.h"
#include "fge/core/json.h"

namespace fge::analysis {
using json::or_null;

nlohmann::json to_json(const AnalyticScores& a) {
  return {{"force_closure_mu", or_null(a.force_closure_mu)},
          {"antipodal_angle_deg", or_null(a.antipodal_angle_deg)},
          {"empty_closing_region", a.empty_closing_region},
          {"closing_region_points", a.closing_region_points},
          {"seal_score", or_null(a.seal_score)},
          {"wrench_score", or_null(a.wrench_score)},
          {"analytic_success", a.analytic_success}};
}

nlohmann::json to_json(const Judgement& j) {
  nlohmann::json lifted = nlohmann::json::array();
  for (const int i : j.lifted) lifted.push_back(i + 1);
  return {{"outcome", to_string(j.outcome)},
          {"reason", j.reason},
          {"target_instance", j.target + 1},
          {"lifted_instances", lifted},
          {"analytic", to_json(j.analytic)},
          {"hold", {{"twist_deg", j.hold.twist_deg}, {"slip_mm", j.hold.slip_mm}}},
          {"sim_time_s", j.sim_time_s},
          {"steps", j.steps}};
}

}  // namespace fge::analysis
