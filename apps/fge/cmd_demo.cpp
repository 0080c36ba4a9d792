// `fge demo`: the main job on a built-in default. Piles parts into a bin by physics, renders the
// pile with the structured-light sensor, runs the grasp pipeline on that depth map for the
// two-finger and the vacuum gripper, and judges the best grasps against the pile's ground truth.

#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "commands.h"
#include "fge/analysis/judge.h"
#include "fge/core/error.h"
#include "fge/core/files.h"
#include "fge/core/json.h"
#include "fge/core/png.h"
#include "fge/datasets/config.h"
#include "fge/datasets/generate.h"
#include "fge/pipeline/overlay.h"
#include "fge/pipeline/pipeline.h"

namespace fge::cli {
namespace {

// The pile's defaults are the library's (pile.h): the same real pile as `fge gen`'s.
std::string default_part_kinds() {
  std::string kinds;
  for (const auto& spec : datasets::PileConfig{}.parts) kinds += (kinds.empty() ? "" : ",") + spec.kind;
  return kinds;
}

struct DemoOptions {
  std::string out = "out/demo", config, parts = default_part_kinds(), grippers = "two_finger,vacuum";
  std::string kernel = "auto";
  std::uint64_t seed = 1;
  int count = datasets::PileConfig{}.count, scene = 0;
  int judge = 3;  // grasps per gripper judged against the ground truth (0: none)
};

// The outcomes of judged grasps in one line: "single_pick, fail (the fingers closed on nothing)".
std::string outcomes_line(const std::vector<analysis::Judgement>& judged) {
  std::string line;
  for (std::size_t r = 0; r < judged.size(); ++r) {
    line += (r ? "; " : "") + std::string("rank ") + std::to_string(r + 1) + " " + analysis::to_string(judged[r].outcome);
    if (!analysis::is_pick(judged[r].outcome)) line += " (" + judged[r].reason + ")";
  }
  return line;
}

void run_demo(const DemoOptions& o) {
  namespace fs = std::filesystem;
  datasets::DatasetConfig config = o.config.empty() ? datasets::DatasetConfig{} : datasets::load_dataset_config(o.config);
  if (o.config.empty()) {
    config.seed = o.seed;
    config.pile.count = o.count;
    config.pile.parts = parts_from_flag(o.parts);
  }
  config.validate(o.config.empty() ? "fge demo" : o.config);
  if (o.scene < 0) throw Error("--scene", "must be 0 or more");
  if (o.judge < 0 || o.judge > 1000) throw Error("--judge", "must be in [0, 1000] grasps per gripper");
  std::vector<pipeline::GripperDescription> grippers;
  std::vector<std::string> gripper_paths;
  for (const std::string& g : split_list(o.grippers)) {
    gripper_paths.push_back(resolve_gripper(g));
    grippers.push_back(pipeline::load_gripper(gripper_paths.back()));
  }
  if (grippers.empty()) throw Error("--grippers", "no gripper given");
  pipeline::PipelineConfig pipeline_config;
  pipeline_config.graspability.kernel = o.kernel;
  pipeline::validate(pipeline_config);

  std::cerr << "fge demo: piling " << config.pile.count << " parts (" << o.parts << ") into the bin, seed " << config.seed
            << " ...\n";
  const std::vector<datasets::Part> models = datasets::make_models(config);
  const datasets::GeneratedScene scene = datasets::generate_scene(config, models, o.scene);
  const analysis::GroundTruthScene truth = analysis::ground_truth(config, models, scene);
  std::cerr << "fge demo: " << scene.pile.parts.size() << " parts at rest after " << scene.pile.steps
            << " physics steps; rendered " << scene.frame.camera.width << "x" << scene.frame.camera.height << "\n";

  const fs::path out(o.out);
  create_directories(o.out);
  sensor::write_frame(scene.frame, (out / "frame").string());
  // The bin's inside at floor level is the workspace: the rim, walls and table still count as
  // obstacles, never as candidates.
  const Rect inside = datasets::bin_image_region(config.pile.bin, scene.frame.camera, scene.frame.camera_pose,
                                                 config.pile.compartment)
                          .inner_at_floor;
  if (inside.empty()) throw Error("bin", "the bin's inside is not in the camera's view");
  Image<std::uint8_t> workspace(scene.frame.camera.width, scene.frame.camera.height, 0);
  for (int y = inside.y; y < inside.bottom(); ++y)
    for (int x = inside.x; x < inside.right(); ++x) workspace(x, y) = 1;
  cv::Mat ws(workspace.height(), workspace.width(), CV_8UC1);
  for (int y = 0; y < workspace.height(); ++y)
    for (int x = 0; x < workspace.width(); ++x) ws.at<std::uint8_t>(y, x) = workspace(x, y) ? 255 : 0;
  png::write((out / "frame" / "workspace.png").string(), png::view_of(ws));

  for (std::size_t k = 0; k < grippers.size(); ++k) {
    const pipeline::PipelineResult r =
        pipeline::run_pipeline(scene.frame.depth_mm, scene.frame.camera, grippers[k], pipeline_config, {}, workspace);
    const fs::path dir = out / fs::path(gripper_paths[k]).stem();
    create_directories(dir.string());
    nlohmann::json doc;
    doc["fge_version"] = FGE_VERSION;
    doc["command"] = invocation();
    doc["input"] = {{"depth", (out / "frame" / "depth.png").string()},
                    {"camera", (out / "frame" / "camera.json").string()},
                    {"workspace_mask", (out / "frame" / "workspace.png").string()},
                    {"gripper", gripper_paths[k]},
                    {"calibration", "identity"}};
    doc["dataset_config"] = datasets::to_json(config);
    doc["scene_index"] = o.scene;
    doc["camera"] = to_json(scene.frame.camera);
    doc["gripper"] = pipeline::to_json(grippers[k]);
    doc["pitch_mm"] = r.pitch_mm;
    doc["config"] = pipeline::to_json(pipeline_config);
    doc["reference_depth_mm"] = r.height_map.reference_depth_mm;
    doc["grasps"] = pipeline::grasps_to_json(r.grasps);
    // Each of the first o.judge grasps on the untouched pile, as if it were the robot's one pick.
    std::vector<analysis::Judgement> judged;
    nlohmann::json judged_doc = nlohmann::json::array();
    for (std::size_t g = 0; g < r.grasps.size() && g < std::size_t(o.judge); ++g) {
      judged.push_back(analysis::judge_grasp(
          truth, grippers[k],
          analysis::grasp_in_world(r.grasps[g], scene.frame.camera, scene.frame.camera_pose, scene.frame.instance_id)));
      judged_doc.push_back(analysis::to_json(judged.back()));
      judged_doc.back()["rank"] = g + 1;
    }
    doc["judged"] = {{"note", "each grasp judged alone on the untouched pile's ground truth (fge eval's judge, "
                              "default options): the outcome the robot's pick would have"},
                     {"grasps", judged_doc}};
    json::write_file((dir / "grasps.json").string(), doc);
    pipeline::write_overlay(r, (dir / "overlay.png").string());
    std::cout << "fge demo: " << grippers[k].name << ": " << r.segmentation.candidates.size() << " candidates, "
              << r.grasps.size() << " grasps in " << r.times.total_ms << " ms (kernel " << o.kernel << ")";
    if (!r.grasps.empty())
      std::cout << "; best at pixel (" << r.grasps[0].x << ", " << r.grasps[0].y << "), theta " << r.grasps[0].theta
                << " rad, score " << r.grasps[0].score;
    if (!judged.empty()) std::cout << "\n  judged against the ground truth: " << outcomes_line(judged);
    std::cout << "\n  wrote " << (dir / "grasps.json").string() << " and " << (dir / "overlay.png").string() << "\n";
  }
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "demo",
      "The main job on a built-in default: pile parts into a bin by rigid-body physics (Bullet), render\n"
      "the pile with the structured-light sensor (Embree; projector shadows, noise, 16-bit quantisation),\n"
      "find grasps on that depth map for each gripper, and judge the best --judge of them against the\n"
      "pile's ground truth in simulation (as fge eval does: would the robot pick the part?). Writes\n"
      "DIR/frame/ (depth.png, camera.json, workspace.png, instance ids, preview) and DIR/<gripper>/\n"
      "(grasps.json with the judged outcomes, overlay.png).");
  cmd->add_option("--out", o->out, "Output directory")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the pile and the sensor noise")->capture_default_str();
  cmd->add_option("--count", o->count, "Parts in the pile")->capture_default_str();
  cmd->add_option("--parts", o->parts, "Part kinds, comma-separated (" + part_kinds_text() + ") or .stl files")
      ->capture_default_str();
  cmd->add_option("--scene", o->scene, "Scene index under the seed")->capture_default_str();
  cmd->add_option("--config", o->config, "Dataset configuration JSON (as for fge gen); replaces --seed, --count, --parts");
  cmd->add_option("--grippers", o->grippers, "Gripper files or shipped names, comma-separated")->capture_default_str();
  cmd->add_option("--kernel", o->kernel, "Count kernel")->capture_default_str();
  cmd->add_option("--judge", o->judge,
                  "Grasps per gripper judged against the pile's ground truth, each alone on the untouched pile (0: none)")
      ->capture_default_str();
  cmd->callback([o]() { run_demo(*o); });
}

}  // namespace fge::cli
