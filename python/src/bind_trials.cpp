// fge.BinClearing: the bin-clearing trials of analysis/trials.h, one episode attempt by attempt,
// with fge's planners or a planner written in Python, judged on the same piles as `fge eval`'s.

#include <memory>
#include <optional>
#include <string>

#include <pybind11/stl.h>

#include "bindings.h"
#include "convert.h"
#include "datasets_convert.h"
#include "fge/analysis/judge.h"
#include "fge/analysis/report.h"
#include "fge/analysis/trials.h"
#include "fge/core/error.h"

namespace fge::python {
namespace {

// A Python callable as a trial planner: planner(depth, camera, workspace) -> a grasp dict (the
// fields of Result.grasps), a fge.Result (its best grasp; its candidates are counted), a list of grasp dicts (the first), or
// None (no grasp on this frame). Called with the GIL held; a Python exception aborts the attempt
// and reaches the caller of attempt() unchanged.
class PythonPlanner final : public analysis::TrialPlanner {
 public:
  explicit PythonPlanner(py::object planner) : planner_(std::move(planner)) {}
  ~PythonPlanner() override {
    py::gil_scoped_acquire gil;
    planner_ = py::object();
  }

  analysis::PlannerOutput plan(const analysis::PlannerInput& input) override {
    py::gil_scoped_acquire gil;
    py::object workspace = py::none();
    if (input.workspace && !input.workspace->empty()) workspace = copy(*input.workspace);
    analysis::PlannerOutput out;
    py::object answer = planner_(copy(*input.depth_mm), from_json(to_json(input.camera)), workspace);
    const std::string what = "planner (" + input.label + ")";
    if (py::hasattr(answer, "grasps") && !py::isinstance<py::dict>(answer)) {  // a fge.Result
      if (py::hasattr(answer, "candidates")) out.candidates = static_cast<int>(py::len(answer.attr("candidates")));
      answer = answer.attr("grasps");
    }
    if (py::isinstance<py::list>(answer) || py::isinstance<py::tuple>(answer)) {
      py::sequence grasps = answer;
      answer = grasps.size() == 0 ? py::object(py::none()) : py::object(grasps[0]);
    }
    if (answer.is_none()) {
      out.note = "the Python planner returned no grasp";
      return out;
    }
    if (!py::isinstance<py::dict>(answer))
      throw Error(what, "returned " + std::string(py::str(py::type::of(answer).attr("__name__"))) +
                            "; expected a grasp dict (one of Result.grasps), a fge.Result, a list of grasps or None");
    const nlohmann::json doc = {{"grasps", nlohmann::json::array({to_json(answer, what)})}};
    out.grasp = analysis::grasps_file_from_json(doc, what).grasps.at(0);
    return out;
  }

 private:
  py::object planner_;
};

// One episode: the configuration (kept alive for the episode, which holds it by reference) and its run.
struct Episode {
  analysis::TrialConfig config;
  std::unique_ptr<analysis::BinClearing> run;
  analysis::AttemptTiming last_timing;
  bool python_planner = false;
};

std::shared_ptr<Episode> make_episode(py::handle parts, py::handle gripper, py::handle planner, py::handle config,
                                      py::handle scene, py::handle judge, std::uint64_t seed, int episode,
                                      std::optional<int> count, std::optional<int> refill_below) {
  auto e = std::make_shared<Episode>();
  analysis::TrialConfig& c = e->config;
  c.seed = seed;
  c.scene = dataset_config_arg(scene);
  if (count) c.scene.pile.count = *count;
  analysis::TrialRow row;
  if (!parts.is_none()) {
    if (!py::isinstance<py::str>(parts))
      throw Error("parts", "must be a part kind name (for a mix, give scene={'pile': {'parts': [...]}})");
    datasets::PartSpec spec;
    spec.kind = parts.cast<std::string>();
    datasets::validate(spec, "parts");
    c.scene.pile.parts = {spec};
  }
  for (const datasets::PartSpec& p : c.scene.pile.parts) row.family += (row.family.empty() ? "" : "+") + (p.name.empty() ? p.kind : p.name);
  row.parts = c.scene.pile.parts;
  row.gripper = gripper_arg(gripper);
  row.gripper_name = py::isinstance<py::str>(gripper) ? gripper.cast<std::string>() : analysis::gripper_type_name(row.gripper);
  row.pipeline = pipeline_config_arg(config);
  c.rows = {row};
  if (!judge.is_none()) {
    if (!py::isinstance<py::dict>(judge)) throw Error("judge", "must be None or a dict of judge options (analysis/judge.h JudgeOptions)");
    c.judge = analysis::judge_options_from_json(to_json(judge, "judge"), "judge");
  }
  c.refill_below = refill_below ? *refill_below : std::min(c.refill_below, c.scene.pile.count);
  c.graspable.drops = 0;  // no graspable-rate study: an episode only
  std::unique_ptr<analysis::TrialPlanner> own;
  if (py::isinstance<py::str>(planner)) {
    c.planner.name = planner.cast<std::string>();
    if (c.planner.name == "command") throw Error("planner", "\"command\" is the CLI's external planner; pass a Python callable instead");
  } else if (PyCallable_Check(planner.ptr())) {
    own = std::make_unique<PythonPlanner>(py::reinterpret_borrow<py::object>(planner));
    e->python_planner = true;
  } else {
    throw Error("planner", "must be a planner name (" + [] {
      std::string names;
      for (const auto& n : analysis::planner_names()) names += (names.empty() ? "" : ", ") + n;
      return names;
    }() + ") or a callable planner(depth, camera, workspace)");
  }
  if (episode < 0) throw Error("episode", "must not be negative");
  c.validate();
  py::gil_scoped_release nogil;
  e->run = std::make_unique<analysis::BinClearing>(e->config, 0, episode, nullptr, 0, std::move(own));
  return e;
}

py::object attempt(Episode& e) {
  analysis::AttemptRecord record;
  {
    py::gil_scoped_release nogil;
    record = e.run->attempt(&e.last_timing);
  }
  return from_json(analysis::to_json(record));
}

}  // namespace

void bind_trials(py::module_& m) {
  py::class_<Episode, std::shared_ptr<Episode>>(m, "BinClearing", R"(One bin-clearing episode of `fge eval`, attempt by attempt.

An episode starts from a fresh pile (the seed, the episode number and the part mix make it; the
same arguments give the same pile and, for a deterministic planner, the same attempts). Each
attempt() refills the bin when fewer than `refill_below` parts remain, renders the pile with the
structured-light sensor, plans on the depth frame, judges the grasp on the ground truth with
physics (fge.judge's judge), takes the lifted parts out and lets the rest settle again.

parts: a part kind (fge.part_kinds()), or None for the scene configuration's mix.
gripper: as for fge.plan. config: the pipeline configuration (as for fge.plan).
planner: "fge" (the paper's method), "random" or "highest" (the baselines), or a Python callable
  planner(depth, camera, workspace) -> grasp dict | fge.Result | list of grasp dicts | None, where
  depth is float32 mm (0 = invalid), camera a camera dict and workspace a uint8 mask of the bin's
  inside (or None). Its grasp needs pixel, theta_rad, depth_mm and depth_below_surface_mm.
scene: a dataset configuration (as for fge.generate_scene: bin, pile, physics, sensor).
judge: judge options by name (analysis/judge.h JudgeOptions), e.g. {"grip_force_n": 10}.
seed, episode: which pile. count: parts in the pile (default: the scene configuration's).
refill_below: refill level (default: 10, or the count if smaller; 0 = only an empty bin).)")
      .def(py::init(&make_episode), py::arg("parts") = "nut", py::arg("gripper") = "two_finger",
           py::arg("planner") = "fge", py::arg("config") = py::none(), py::arg("scene") = py::none(),
           py::arg("judge") = py::none(), py::arg("seed") = 1, py::arg("episode") = 0, py::arg("count") = py::none(),
           py::arg("refill_below") = py::none())
      .def("attempt", &attempt, R"(Runs the next attempt and returns its record, as records.json holds it:
{row, episode, attempt, parts_in_bin, refilled, outcome (single_pick, multiple_pick, fail,
collision, no_grasp), reason, candidates, pixel, theta_rad, score, depth_mm, depth_below_surface_mm,
target_model, lifted, fell_out, analytic {...}}.)")
      .def_property_readonly("attempts_done", [](const Episode& e) { return e.run->attempts_done(); })
      .def_property_readonly("parts",
                             [](const Episode& e) {
                               py::list parts;
                               for (const datasets::PlacedPart& p : e.run->parts()) {
                                 py::dict d;
                                 d["model"] = p.model;
                                 d["pose"] = matrix4(p.pose);
                                 parts.append(d);
                               }
                               return parts;
                             },
                             "The parts in the bin now: model (index into the mix), pose (world, 4x4 mm).")
      .def_property_readonly("last_timing",
                             [](const Episode& e) {
                               const analysis::AttemptTiming& t = e.last_timing;
                               py::dict d;
                               d["render_ms"] = t.render_ms;
                               d["plan_ms"] = t.plan_ms;
                               d["judge_ms"] = t.judge_ms;
                               d["settle_ms"] = t.settle_ms;
                               d["total_ms"] = t.total_ms;
                               return d;
                             },
                             "Wall times of the last attempt (ms; not part of the record, which is deterministic).")
      .def_property_readonly("config",
                             [](const Episode& e) {
                               nlohmann::json c = analysis::to_json(e.config);
                               if (e.python_planner) c["planner"] = {{"name", "python"}};
                               return from_json(c);
                             },
                             "The whole trial configuration (as report.json's \"config\"; planner \"python\" for a callable).")
      .def("__len__", [](const Episode& e) { return e.run->parts().size(); });
}

}  // namespace fge::python
