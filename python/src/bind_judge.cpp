// fge.GroundTruth, fge.judge and fge.grasp_in_world: the judge of analysis/judge.h, so a grasp
// planned in Python (by fge or by any other planner) is scored on the same piles as fge's own.

#include <memory>
#include <string>

#include <pybind11/stl.h>

#include "bindings.h"
#include "convert.h"
#include "datasets_convert.h"
#include "fge/analysis/judge.h"
#include "fge/analysis/report.h"
#include "fge/analysis/trials_planners.h"
#include "fge/core/error.h"

namespace fge::python {
namespace {

// A scene's ground truth with the instance map of the frame the planner saw (which part a grasp
// pixel shows: the judge's target).
struct GroundTruth {
  analysis::GroundTruthScene scene;
  Image<std::uint16_t> instance_id;
};

std::shared_ptr<GroundTruth> truth_of_generated(const GeneratedScene& g) {
  auto t = std::make_shared<GroundTruth>();
  py::gil_scoped_release nogil;
  t->scene = analysis::ground_truth(g.config, g.models, g.scene);
  t->instance_id = g.scene.frame.instance_id;
  return t;
}

std::shared_ptr<GroundTruth> truth_of_dataset(const datasets::Dataset& d, int index) {
  if (index < 0 || index >= d.scene_count())
    throw Error("scene_index", std::to_string(index) + " is outside 0.." + std::to_string(d.scene_count() - 1));
  auto t = std::make_shared<GroundTruth>();
  py::gil_scoped_release nogil;
  datasets::DatasetScene s = d.load_scene(index);
  t->scene = analysis::ground_truth(d, s);
  t->instance_id = std::move(s.instance_id);
  return t;
}

// A grasp as Result.grasps (or grasps.json's "grasps") holds it, through the trials' strict reader.
pipeline::Grasp grasp_arg(py::handle grasp) {
  if (!py::isinstance<py::dict>(grasp))
    throw Error("grasp", "must be a dict with the fields of grasps.json's grasps (one of Result.grasps)");
  nlohmann::json doc = {{"grasps", nlohmann::json::array({to_json(grasp, "grasp")})}};
  return analysis::grasps_file_from_json(doc, "grasp").grasps.at(0);
}

// The grasp in the world frame: a pipeline grasp dict (back-projected with the scene's camera
// and pose), or a 4x4 hand_in_world matrix with the instance aimed at.
analysis::GraspToJudge grasp_to_judge(const GroundTruth& t, py::handle grasp, py::handle target_instance) {
  analysis::GraspToJudge g;
  if (py::isinstance<py::dict>(grasp)) {
    if (!target_instance.is_none())
      throw Error("target_instance", "only goes with a 4x4 hand_in_world grasp (a grasp dict's target is the part at its pixel)");
    const pipeline::Grasp p = grasp_arg(grasp);
    g = analysis::grasp_in_world(p, t.scene.camera, t.scene.camera_pose, t.instance_id);
  } else {
    g.hand_in_world = isometry_arg(grasp, "grasp");
    if (!target_instance.is_none()) {
      const int id = target_instance.cast<int>();
      if (id < 0 || id > static_cast<int>(t.scene.parts.size()))
        throw Error("target_instance", std::to_string(id) + " is not a part of the scene (0.." +
                                           std::to_string(t.scene.parts.size()) + ")");
      g.target_instance = id;
    }
  }
  return g;
}

py::dict grasp_in_world_dict(const analysis::GraspToJudge& g) {
  py::dict d;
  d["hand_in_world"] = matrix4(g.hand_in_world);
  d["target_instance"] = g.target_instance;
  return d;
}

py::dict judgement_dict(const analysis::Judgement& j, const analysis::GraspToJudge& g) {
  py::list after;
  for (const Eigen::Isometry3f& p : j.parts_after) after.append(matrix4(p));
  py::dict d;
  d["outcome"] = analysis::to_string(j.outcome);
  d["picked"] = analysis::is_pick(j.outcome);
  d["reason"] = j.reason;
  d["target"] = j.target;
  d["lifted"] = j.lifted;
  d["parts_after"] = after;
  d["analytic"] = from_json(analysis::to_json(j.analytic));
  d["twist_deg"] = j.hold.twist_deg;
  d["slip_mm"] = j.hold.slip_mm;
  d["sim_time_s"] = j.sim_time_s;
  d["steps"] = j.steps;
  d["hand_in_world"] = matrix4(g.hand_in_world);
  d["target_instance"] = g.target_instance;
  return d;
}

}  // namespace

void bind_judge(py::module_& m) {
  py::class_<GroundTruth, std::shared_ptr<GroundTruth>>(m, "GroundTruth", R"(What a simulation knows about one scene.

The bin, the part models (meshes and convex pieces, density), every part's world pose (4x4 mm),
the physics of the pile, the camera and its pose, and the instance map of the frame the planner
saw. Made by fge.ground_truth from a fge.GeneratedScene or a scene of a fge.Dataset.)")
      .def_property_readonly("camera", [](const GroundTruth& t) { return from_json(to_json(t.scene.camera)); })
      .def_property_readonly("camera_pose", [](const GroundTruth& t) { return matrix4(t.scene.camera_pose); },
                             "Camera frame -> world, 4x4 mm.")
      .def_property_readonly("parts",
                             [](const GroundTruth& t) {
                               py::list parts;
                               for (std::size_t k = 0; k < t.scene.parts.size(); ++k) {
                                 py::dict d;
                                 d["instance_id"] = static_cast<int>(k + 1);
                                 d["model"] = t.scene.parts[k].model;
                                 d["pose"] = matrix4(t.scene.parts[k].pose);
                                 parts.append(d);
                               }
                               return parts;
                             },
                             "The parts in the bin: instance_id (index + 1), model, pose (world, 4x4 mm).")
      .def_property_readonly("instance_id", [](py::object self) { return view(self.cast<const GroundTruth&>().instance_id, self); },
                             "The frame's instance ids (uint16; 0 = nothing, else the part or the bin).")
      .def("__len__", [](const GroundTruth& t) { return t.scene.parts.size(); });

  m.def("ground_truth", &truth_of_generated, py::arg("scene"),
        "The ground truth of a generated scene (fge.generate_scene): what fge.judge scores against.");
  m.def("ground_truth", &truth_of_dataset, py::arg("dataset"), py::arg("scene_index"),
        "The ground truth of scene `scene_index` of a fge.Dataset (models rebuilt from its configuration).");
  m.def("judge_types", &analysis::judge_types, "The gripper types a judge exists for.");
  m.def(
      "grasp_in_world",
      [](const GroundTruth& truth, py::handle grasp) {
        return grasp_in_world_dict(grasp_to_judge(truth, grasp, py::none()));
      },
      py::arg("truth"), py::arg("grasp"),
      "A grasp dict (one of Result.grasps) in the world frame of `truth`: {hand_in_world (4x4: +z the "
      "approach, +x the closing direction, mm), target_instance (the part at the grasp pixel, 0 = none)}.");
  m.def(
      "judge",
      [](const GroundTruth& truth, py::handle grasp, py::handle gripper, py::handle target_instance, py::handle options) {
        const pipeline::GripperDescription g = gripper_arg(gripper);
        analysis::JudgeOptions o;
        if (!options.is_none()) {
          if (!py::isinstance<py::dict>(options))
            throw Error("options", "must be None or a dict of judge options (analysis/judge.h JudgeOptions)");
          o = analysis::judge_options_from_json(to_json(options, "options"), "options");
        }
        const analysis::GraspToJudge h = grasp_to_judge(truth, grasp, target_instance);
        analysis::Judgement j;
        {
          py::gil_scoped_release nogil;
          j = analysis::judge_grasp(truth.scene, g, h, o);
        }
        return judgement_dict(j, h);
      },
      py::arg("truth"), py::arg("grasp"), py::arg("gripper") = "two_finger", py::arg("target_instance") = py::none(),
      py::arg("options") = py::none(),
      R"(Judges one grasp on a scene's ground truth, as `fge eval` does (geometry, then Bullet).

truth: a fge.GroundTruth. grasp: a grasp dict (one of Result.grasps, or any planner's grasp with
pixel, theta_rad, depth_mm, depth_below_surface_mm), or a 4x4 hand_in_world matrix (mm) with
target_instance. gripper: as for fge.plan (the judge of its type is used). options: None (the defaults) or a
dict of judge options by name (analysis/judge.h JudgeOptions, e.g. {"grip_force_n": 10}). Returns {outcome (single_pick, multiple_pick, fail, collision), picked,
reason, target, lifted, parts_after, analytic {...}, twist_deg, slip_mm, sim_time_s, steps,
hand_in_world, target_instance}. Deterministic: the same inputs give the same judgement.)");
}

}  // namespace fge::python
