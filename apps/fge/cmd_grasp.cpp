// `fge grasp`: one depth map in, ranked grasps (grasps.json) and a picture (overlay.png) out.

#include <cmath>
#include <cstdio>
#include <limits>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "depth_input.h"
#include "fge/core/error.h"
#include "fge/kernels/registry.h"
#include "fge/pipeline/overlay.h"
#include "fge/pipeline/pipeline.h"

namespace fge::cli {
namespace {

struct GraspOptions {
  std::string depth, camera, gripper = "two_finger", out, config, calibration, workspace, workspace_mask;
  std::string kernel, depth_unit, range8, background;
  // Unset flags keep these sentinels, so a user's 0 or -1 still reaches validation.
  static constexpr int unset = std::numeric_limits<int>::min();
  int orientations = unset, candidates = unset, threads = unset, kernel_threads = unset, min_area = unset;
  double depth_scale = NAN, reference_depth = NAN, working_distance = NAN, tau = NAN, sigma = NAN;
};


Rect parse_rect(const std::string& text, const std::string& flag) {
  Rect r;
  char c1, c2, c3;
  std::istringstream in(text);
  if (!(in >> r.x >> c1 >> r.y >> c2 >> r.width >> c3 >> r.height) || c1 != ',' || c2 != ',' || c3 != ',' ||
      !(in >> std::ws).eof())
    throw Error(flag + " " + text, "expected x,y,w,h in pixels");
  if (r.width <= 0 || r.height <= 0) throw Error(flag + " " + text, "width and height must be positive");
  return r;
}

void write_json(const nlohmann::json& j, const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) throw Error(path.string(), "cannot write");
  out << j.dump(2) << "\n";
  if (!out) throw Error(path.string(), "error while writing");
}

nlohmann::json candidates_to_json(const pipeline::PipelineResult& r) {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t k = 0; k < r.segmentation.candidates.size(); ++k) {
    const pipeline::Candidate& c = r.segmentation.candidates[k];
    const pipeline::CandidateGrasp& g = r.candidates[k];
    out.push_back({{"id", c.id},
                   {"area_px", c.area_px},
                   {"bounds", {c.bounds.x, c.bounds.y, c.bounds.width, c.bounds.height}},
                   {"centroid", {c.centroid.x(), c.centroid.y()}},
                   {"mean_height_mm", c.mean_height_mm},
                   {"surface_height_mm", c.surface_height_mm},
                   {"fit", c.fit == pipeline::SurfaceFit::plane ? "plane" : "quadric"},
                   {"plane_rms_mm", c.plane_rms_mm},
                   {"fit_rms_mm", c.fit_rms_mm},
                   {"tilt_deg", c.tilt_deg},
                   {"graspable", g.found},
                   {"skipped", g.skipped},
                   {"score", g.score}});
  }
  return out;
}

void run_grasp(const GraspOptions& o, const std::string& command_line) {
  namespace fs = std::filesystem;
  using namespace fge::pipeline;
  PipelineConfig config = o.config.empty() ? PipelineConfig{} : load_pipeline_config(o.config);
  // Flags override the configuration file.
  if (!o.kernel.empty()) config.graspability.kernel = o.kernel;
  const int unset = GraspOptions::unset;
  if (o.orientations != unset) config.graspability.orientations = o.orientations;
  if (o.candidates != unset) config.segmentation.max_candidates = o.candidates;
  if (o.threads != unset) config.graspability.threads = o.threads;
  if (o.kernel_threads != unset) config.graspability.kernel_threads = o.kernel_threads;
  if (o.min_area != unset) config.segmentation.min_area_px = o.min_area;
  if (!std::isnan(o.depth_scale)) {
    if (!(o.depth_scale > 0)) throw Error("--depth-scale", "must be a positive number of mm per unit");
    config.depth.depth_scale = o.depth_scale;
  }
  if (!o.depth_unit.empty()) config.depth.float_unit = o.depth_unit;
  if (!o.range8.empty()) {
    char comma;
    std::istringstream in(o.range8);
    if (!(in >> config.depth.range8.near_mm >> comma >> config.depth.range8.far_mm) || comma != ',')
      throw Error("--range8 " + o.range8, "expected near,far in mm");
  }
  if (!std::isnan(o.reference_depth)) config.height_map.reference_depth_mm = o.reference_depth;
  if (!std::isnan(o.working_distance)) config.working_distance_mm = o.working_distance;
  if (!std::isnan(o.tau)) config.segmentation.edge_threshold_mm = o.tau;
  if (!std::isnan(o.sigma)) config.graspability.gaussian_sigma_px = o.sigma;
  if (!o.workspace.empty()) config.segmentation.workspace = parse_rect(o.workspace, "--workspace");
  if (!o.workspace_mask.empty()) config.segmentation.workspace_mask_path = o.workspace_mask;
  if (!o.background.empty()) config.height_map.background_path = o.background;
  validate(config);  // nonsense values fail before any work

  const std::string gripper_path = resolve_gripper(o.gripper);
  const GripperDescription gripper = load_gripper(gripper_path);
  const HandEyeCalibration calibration = o.calibration.empty() ? HandEyeCalibration{} : load_calibration(o.calibration);

  DepthInput input = read_depth_input(o.depth, o.camera, config.depth);
  const CameraIntrinsics camera = input.camera;
  const Image<float> depth = std::move(input.depth_mm);
  const std::string depth_source = input.source;
  if (!config.height_map.background_path.empty()) {
    if (depth_source == "builtin") throw Error("--background", "needs --depth and --camera");
    config.height_map.background =
        std::make_shared<const Image<float>>(load_depth(config.height_map.background_path, camera, config.depth));
  }
  Image<std::uint8_t> workspace_mask;
  if (!config.segmentation.workspace_mask_path.empty()) {
    if (!config.segmentation.workspace.empty()) throw Error("--workspace-mask", "give either --workspace or --workspace-mask");
    workspace_mask = load_workspace_mask(config.segmentation.workspace_mask_path);
  }

  const PipelineResult r = run_pipeline(depth, camera, gripper, config, calibration, workspace_mask);

  const fs::path out(o.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw Error(o.out, "cannot create output directory");
  if (depth_source == "builtin") {
    // Keep the scene's input beside its result, so the run can be repeated from files.
    save_depth_png16(depth, camera.depth_scale, (out / "depth.png").string());
    save_camera(camera, (out / "camera.json").string());
  }
  nlohmann::json doc;
  doc["fge_version"] = FGE_VERSION;
  doc["command"] = command_line;
  doc["input"] = {{"depth", depth_source},
                  {"camera", o.camera.empty() ? std::string("builtin") : o.camera},
                  {"gripper", gripper_path},
                  {"calibration", o.calibration.empty() ? std::string("identity") : o.calibration}};
  doc["camera"] = to_json(camera);
  doc["gripper"] = to_json(gripper);
  doc["pitch_mm"] = r.pitch_mm;
  doc["orientations"] = r.gripper.orientations();
  doc["config"] = to_json(config);
  doc["calibration"] = to_json(calibration);
  doc["reference_depth_mm"] = r.height_map.reference_depth_mm;
  doc["valid_pixels"] = r.height_map.valid_count;
  doc["regions"] = r.segmentation.region_count;
  doc["candidates"] = candidates_to_json(r);
  doc["grasps"] = grasps_to_json(r.grasps);
  write_json(doc, out / "grasps.json");
  write_overlay(r, (out / "overlay.png").string());
  // Timings vary run to run, so they stay out of grasps.json (which is reproducible to the byte).
  write_json({{"height_map_ms", r.times.height_map_ms},
              {"gripper_ms", r.times.gripper_ms},
              {"segmentation_ms", r.times.segmentation_ms},
              {"graspability_ms", r.times.graspability_ms},
              {"total_ms", r.times.total_ms}},
             out / "timing.json");

  std::cout << "fge grasp: " << depth_source << " " << depth.width() << "x" << depth.height() << ", gripper "
            << gripper.name << " (" << r.gripper.orientations() << " orientations, " << r.pitch_mm
            << " mm/px), kernel " << config.graspability.kernel << ": " << r.segmentation.candidates.size()
            << " candidates, " << r.grasps.size() << " grasps in " << r.times.total_ms << " ms\n";
  if (!r.grasps.empty()) {
    const Grasp& g = r.grasps.front();
    std::cout << "best: pixel (" << g.x << ", " << g.y << "), theta " << g.theta << " rad, score " << g.score
              << ", sensor (" << g.pose.sensor_mm.x() << ", " << g.pose.sensor_mm.y() << ", " << g.pose.sensor_mm.z()
              << ") mm\n";
  }
  std::cout << "wrote " << (out / "grasps.json").string() << " and " << (out / "overlay.png").string() << "\n";
}

}  // namespace

void add_grasp_command(CLI::App& app) {
  auto o = std::make_shared<GraspOptions>();
  std::string known;
  for (const auto& n : kernels::kernel_names()) known += (known.empty() ? "" : "|") + n;
  CLI::App* cmd = app.add_subcommand(
      "grasp",
      "Find ranked grasp poses on one depth map (the paper's method).\n"
      "Without --depth it runs on the built-in synthetic scene (boxes and cylinders on a floor).\n"
      "Writes DIR/grasps.json (ranked grasps with poses and the full configuration used) and\n"
      "DIR/overlay.png (height map, graspable poses in sky blue, best grasp outlined).");
  cmd->add_option("--depth", o->depth,
                  "Depth map: 16-bit PNG (x depth_scale mm), 8-bit PNG (see --range8), .npy float (see\n"
                  "--depth-unit) or uint16, float TIFF/EXR. 0 or NaN = no measurement.");
  cmd->add_option("--camera", o->camera, "Intrinsics: BOP camera.json (fx, fy, cx, cy, width, height, depth_scale) or a 3x3 matrix text file");
  cmd->add_option("--gripper", o->gripper,
                  "Gripper description JSON, or the name of a shipped one (two_finger, vacuum,\n"
                  "three_finger_closing, three_finger_opening, mask_pair)")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output directory")->required();
  cmd->add_option("--kernel", o->kernel, "Count kernel: " + known + " (default naive)");
  cmd->add_option("--orientations,-N", o->orientations, "N, orientations over the gripper's symmetry period (default 8)");
  cmd->add_option("--candidates,-K", o->candidates, "K, candidate segments kept, highest first (default 9)");
  cmd->add_option("--config", o->config, "Pipeline configuration JSON (sections depth, height_map, segmentation, graspability); flags override it");
  cmd->add_option("--calibration", o->calibration, "Hand-eye calibration JSON {R_sh, t_sh (mm), theta_offset (rad)}; identity by default");
  cmd->add_option("--workspace", o->workspace, "Candidates only from this rectangle x,y,w,h (px); everything still counts for collisions");
  cmd->add_option("--workspace-mask", o->workspace_mask, "Candidates only where this PNG is non-zero (the bin's inside)");
  cmd->add_option("--depth-scale", o->depth_scale, "mm per unit of a 16-bit depth PNG (default: the camera file's depth_scale)");
  cmd->add_option("--depth-unit", o->depth_unit, "Unit of float depth (.npy, TIFF, EXR): m or mm (default m)");
  cmd->add_option("--range8", o->range8, "Working range near,far in mm of an 8-bit depth PNG (255 = near; default 300,400)");
  cmd->add_option("--background", o->background,
                  "Depth frame of the empty bin (same camera and format): heights are measured from it\n"
                  "where it has a measurement, so a tilted camera or sloped floor still works");
  cmd->add_option("--reference-depth", o->reference_depth, "Depth of the reference plane (bin floor), mm (default: 99th percentile of valid depth)");
  cmd->add_option("--working-distance", o->working_distance, "Nominal distance for the pixel pitch, mm (default: median valid depth)");
  cmd->add_option("--tau", o->tau, "Edge threshold: height step between neighbours that separates segments, mm (default 2)");
  cmd->add_option("--min-area", o->min_area, "Smallest candidate segment, px (default 60)");
  cmd->add_option("--sigma", o->sigma, "Gaussian sigma of the graspability map, px (default 2; 0 = none)");
  cmd->add_option("--threads", o->threads, "Candidates evaluated in parallel (default 1; results do not depend on it)");
  cmd->add_option("--kernel-threads", o->kernel_threads, "Threads inside one kernel call (default 1)");
  cmd->callback([o]() { run_grasp(*o, invocation()); });
}

}  // namespace fge::cli
