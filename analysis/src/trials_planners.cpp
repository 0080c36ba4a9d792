// Planners of a bin-clearing trial (trials_planners.h): fge itself, an external command, the
// registry by name, and the reader of fge's grasps.json schema. The baselines are in baselines.cpp.

#include "fge/analysis/trials_planners.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "baselines.h"
#include "fge/core/error.h"
#include "fge/core/files.h"
#include "fge/core/json.h"
#include "fge/pipeline/depth_io.h"

namespace fge::analysis {
namespace {

namespace fs = std::filesystem;

// The paper's method: the best-ranked grasp of the pipeline.
class FgePlanner final : public TrialPlanner {
 public:
  FgePlanner(const pipeline::GripperDescription& gripper, const pipeline::PipelineConfig& config)
      : planner_(gripper, config) {}

  PlannerOutput plan(const PlannerInput& in) override {
    if (!in.depth_mm || in.depth_mm->empty()) throw Error(in.label, "planner got no depth frame");
    static const Image<std::uint8_t> no_mask;
    const pipeline::PipelineResult& r = planner_.plan(*in.depth_mm, in.camera, in.workspace ? *in.workspace : no_mask);
    PlannerOutput out;
    out.candidates = static_cast<int>(r.segmentation.candidates.size());
    if (r.grasps.empty())
      out.note = r.segmentation.candidates.empty() ? "no candidate segment" : "no graspable pose on any candidate";
    else
      out.grasp = r.grasps.front();
    return out;
  }

 private:
  pipeline::GraspPlanner planner_;
};

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = 0; (at = text.find(from, at)) != std::string::npos; at += to.size()) text.replace(at, from.size(), to);
  return text;
}

std::string last_line(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// Another planner as a process per frame: depth and camera in, grasps.json out.
class CommandPlanner final : public TrialPlanner {
 public:
  CommandPlanner(const PlannerSpec& spec, int worker) : command_(spec.command) {
    const fs::path base = spec.work_dir.empty() ? fs::temp_directory_path() / "fge_planner" : fs::path(spec.work_dir);
    dir_ = base / ("worker_" + std::to_string(worker));
    create_directories((dir_ / "out").string());
  }

  PlannerOutput plan(const PlannerInput& in) override {
    if (!in.depth_mm || in.depth_mm->empty()) throw Error(in.label, "planner got no depth frame");
    const fs::path depth = dir_ / "depth.png", camera = dir_ / "camera.json", out_dir = dir_ / "out";
    const fs::path grasps = out_dir / "grasps.json", log = dir_ / "planner.log";
    std::error_code ec;
    fs::remove(grasps, ec);
    pipeline::save_depth_png16(*in.depth_mm, in.camera.depth_scale, depth.string());
    save_camera(in.camera, camera.string());
    std::string cmd = replace_all(command_, "{depth}", shell_quote(depth.string()));
    cmd = replace_all(cmd, "{camera}", shell_quote(camera.string()));
    cmd = replace_all(cmd, "{out}", shell_quote(out_dir.string()));
    // On lines of its own, so a comment in the command cannot swallow the redirection.
    const std::string full = "(\n" + cmd + "\n) > " + shell_quote(log.string()) + " 2>&1 < /dev/null";
    const int status = std::system(full.c_str());
    if (status == -1) throw Error("--planner-cmd", "cannot start a shell for: " + command_);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      const std::string how = WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                                : "signal " + std::to_string(WIFSIGNALED(status) ? WTERMSIG(status) : 0);
      const std::string tail = last_line(log);
      throw Error("--planner-cmd", "failed with " + how + " on " + in.label + (tail.empty() ? "" : ": " + tail) +
                                       " (command: " + cmd + ")");
    }
    if (!fs::is_regular_file(grasps))
      throw Error("--planner-cmd", "wrote no " + grasps.string() + " on " + in.label + " (command: " + cmd + ")");
    const GraspsFile file = read_grasps_file(grasps.string());
    check_grasps_frame(file, in.camera, depth.string(), grasps.string());
    PlannerOutput out;
    if (file.grasps.empty())
      out.note = "the planner returned no grasp";
    else
      out.grasp = file.grasps.front();
    return out;
  }

 private:
  std::string command_;
  fs::path dir_;
};

pipeline::Grasp grasp_from_json(const nlohmann::json& j, const std::string& source, const std::string& path) {
  json::ObjectReader r(j, source, path);
  pipeline::Grasp g;
  const nlohmann::json& pixel = r.at("pixel");
  json::to_numbers(pixel, source, r.path("pixel"), 2);  // an array of two numbers ...
  g.x = json::to_int(pixel[0], source, r.path("pixel") + "[0]");  // ... each a whole one
  g.y = json::to_int(pixel[1], source, r.path("pixel") + "[1]");
  r.require("theta_rad", g.theta);
  r.require("depth_mm", g.depth_mm);
  r.require("depth_below_surface_mm", g.depth_below_surface_mm);
  r.read("rank", g.rank);
  r.read("score", g.score);
  r.read("orientation", g.orientation);
  r.read("candidate", g.candidate);
  r.read("depth_source", g.depth_source);
  // Pose fields `fge grasp` writes: checked for shape, not used (the judge derives the pose from
  // pixel, theta, Z_s and d_eff with the simulation's exact calibration).
  if (const auto* v = r.find("sensor_position_mm")) json::to_numbers(*v, source, r.path("sensor_position_mm"), 3);
  if (const auto* v = r.find("world_position_mm")) json::to_numbers(*v, source, r.path("world_position_mm"), 3);
  if (const auto* v = r.find("world_rotation")) {
    if (!v->is_array() || v->size() != 3) throw Error(r.where("world_rotation"), "must be a 3x3 array");
    for (std::size_t i = 0; i < 3; ++i)
      json::to_numbers((*v)[i], source, r.path("world_rotation") + "[" + std::to_string(i) + "]", 3);
  }
  if (const auto* v = r.find("yaw_rad")) json::to_number(*v, source, r.path("yaw_rad"));
  r.finish();
  if (!(g.depth_mm > 0)) throw Error(r.where("depth_mm"), "must be a positive depth in mm");
  if (g.depth_below_surface_mm < 0) throw Error(r.where("depth_below_surface_mm"), "must not be negative");
  return g;
}

}  // namespace

void PlannerSpec::validate() const {
  bool known = false;
  for (const auto& n : planner_names()) known = known || n == name;
  if (!known) {
    std::string list;
    for (const auto& n : planner_names()) list += (list.empty() ? "" : ", ") + n;
    throw Error("--planner " + name, "unknown planner (known: " + list + ")");
  }
  if (name == "command") {
    if (command.empty()) throw Error("--planner-cmd", "the command planner needs a command");
    for (const char* p : {"{depth}", "{camera}", "{out}"})
      if (command.find(p) == std::string::npos)
        throw Error("--planner-cmd", std::string("the command must contain ") + p + " (got: " + command + ")");
  } else if (!command.empty()) {
    throw Error("--planner-cmd", "given with --planner " + name + " (a command is its own planner)");
  }
}

const std::vector<std::string>& planner_names() {
  static const std::vector<std::string> names = {"fge", "random", "highest", "command"};
  return names;
}

std::unique_ptr<TrialPlanner> make_planner(const PlannerSpec& spec, const pipeline::GripperDescription& gripper,
                                           const pipeline::PipelineConfig& config, int worker) {
  spec.validate();
  if (spec.name == "fge") return std::make_unique<FgePlanner>(gripper, config);
  if (spec.name == "random") return detail::make_random_planner(gripper, config);
  if (spec.name == "highest") return detail::make_highest_planner(gripper, config);
  return std::make_unique<CommandPlanner>(spec, worker);
}

GraspsFile grasps_file_from_json(const nlohmann::json& j, const std::string& source) {
  json::ObjectReader r(j, source);
  GraspsFile file;
  if (const auto* camera = r.find("camera")) file.camera = camera_from_json(*camera, source, "camera");
  if (const auto* input = r.find("input")) {
    json::ObjectReader in(*input, source, "input");
    in.read("depth", file.input_depth);
    std::string ignored;
    for (const char* key : {"camera", "gripper", "calibration", "workspace_mask"}) in.read(key, ignored);
    in.finish();
  }
  // The rest of what `fge grasp` and `fge demo` write: provenance, not needed to judge.
  for (const char* key : {"fge_version", "command", "gripper", "pitch_mm", "gaussian_sigma_px", "orientations", "config",
                          "calibration", "reference_depth_mm", "valid_pixels", "regions", "candidates", "dataset_config",
                          "scene_index", "workspace", "workspace_pixels", "workspace_bounds", "warnings", "container",
                          "height_reference", "noise", "specks", "front_end"})
    r.find(key);
  const nlohmann::json& grasps = r.at("grasps");
  if (!grasps.is_array()) throw Error(r.where("grasps"), "must be an array of grasps");
  for (std::size_t i = 0; i < grasps.size(); ++i)
    file.grasps.push_back(grasp_from_json(grasps[i], source, "grasps[" + std::to_string(i) + "]"));
  r.finish();
  return file;
}

GraspsFile read_grasps_file(const std::string& path) { return grasps_file_from_json(json::read_file(path), path); }

void check_grasps_frame(const GraspsFile& file, const CameraIntrinsics& camera, const std::string& expected_depth_suffix,
                        const std::string& source) {
  const std::string wrong = "grasps file for the wrong frame: ";
  if (file.camera) {
    const CameraIntrinsics& c = *file.camera;
    auto same = [](double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b)); };
    if (!same(c.fx, camera.fx) || !same(c.fy, camera.fy) || !same(c.cx, camera.cx) || !same(c.cy, camera.cy) ||
        (c.width != 0 && c.width != camera.width) || (c.height != 0 && c.height != camera.height)) {
      std::ostringstream m;
      m << wrong << "its camera (fx " << c.fx << ", fy " << c.fy << ", cx " << c.cx << ", cy " << c.cy << ", " << c.width
        << "x" << c.height << ") is not this frame's (fx " << camera.fx << ", fy " << camera.fy << ", cx " << camera.cx
        << ", cy " << camera.cy << ", " << camera.width << "x" << camera.height << ")";
      throw Error(source, m.str());
    }
  }
  if (!expected_depth_suffix.empty() && !file.input_depth.empty() && !file.input_depth.ends_with(expected_depth_suffix))
    throw Error(source, wrong + "planned on " + file.input_depth + ", expected " + expected_depth_suffix);
  for (std::size_t i = 0; i < file.grasps.size(); ++i) {
    const pipeline::Grasp& g = file.grasps[i];
    if (g.x < 0 || g.y < 0 || g.x >= camera.width || g.y >= camera.height)
      throw Error(source, wrong + "grasps[" + std::to_string(i) + "] pixel (" + std::to_string(g.x) + ", " +
                              std::to_string(g.y) + ") is outside the " + std::to_string(camera.width) + "x" +
                              std::to_string(camera.height) + " image");
  }
}

}  // namespace fge::analysis
