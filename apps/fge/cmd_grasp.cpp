// `fge grasp`: one depth map in, ranked grasps (grasps.json) and a picture (overlay.png) out.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "depth_input.h"
#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/kernels/registry.h"
#include "fge/pipeline/gripper_type.h"
#include "fge/pipeline/maps.h"
#include "fge/pipeline/overlay.h"
#include "fge/pipeline/pipeline.h"

namespace fge::cli {
namespace {

using pipeline::PipelineConfig;

struct GraspOptions {
  std::string depth, camera, gripper = "two_finger", out, config, calibration, workspace_mask, background, dump_maps;
  std::string workspace, range8, tau;
  // Flags bound to a configuration holding the defaults (shown in --help); a flag given on the
  // command line overrides the configuration file (`overrides`), one not given leaves it alone.
  PipelineConfig flags;
  std::string sigma_unit = to_string(PipelineConfig{}.graspability.gaussian_sigma_unit);
  std::vector<std::function<void(PipelineConfig&)>> overrides;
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

WorkingRange parse_range(const std::string& text) {
  WorkingRange range;
  char comma;
  std::istringstream in(text);
  if (!(in >> range.near_mm >> comma >> range.far_mm) || comma != ',' || !(in >> std::ws).eof())
    throw Error("--range8 " + text, "expected near,far in mm");
  return range;
}

pipeline::SigmaUnit parse_sigma_unit(const std::string& text) {
  for (pipeline::SigmaUnit u : {pipeline::SigmaUnit::px, pipeline::SigmaUnit::mm, pipeline::SigmaUnit::contact_width})
    if (text == to_string(u)) return u;
  throw Error("--sigma-unit " + text, "must be px, mm or contact_width");
}

void write_json(const nlohmann::json& j, const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) throw Error(path.string(), "cannot write");
  out << json::dump(j);
  out.close();
  if (!out) throw Error(path.string(), "error while writing");
}

// Stage 1: the configuration file, then the flags given over it; checked before any work.
PipelineConfig grasp_config(const GraspOptions& o) {
  PipelineConfig config = o.config.empty() ? PipelineConfig{} : pipeline::load_pipeline_config(o.config);
  for (const auto& apply : o.overrides) apply(config);
  if (o.workspace == "auto" || o.workspace == "full") {
    config.segmentation.workspace = {};
    config.segmentation.workspace_auto = o.workspace == "auto";
  } else if (!o.workspace.empty()) {
    config.segmentation.workspace = parse_rect(o.workspace, "--workspace");
  }
  if (!o.workspace_mask.empty()) config.segmentation.workspace_mask_path = o.workspace_mask;
  if (!o.background.empty()) config.height_map.background_path = o.background;
  pipeline::validate(config);
  return config;
}

struct GraspInputs {
  std::string gripper_path;
  pipeline::GripperDescription gripper;
  pipeline::HandEyeCalibration calibration;
  DepthInput depth;
  Image<std::uint8_t> workspace_mask;
};

// Stage 2: every input file, read and checked.
GraspInputs load_inputs(const GraspOptions& o, PipelineConfig& config) {
  GraspInputs in;
  in.gripper_path = resolve_gripper(o.gripper);
  in.gripper = pipeline::load_gripper(in.gripper_path);
  if (!o.calibration.empty()) in.calibration = pipeline::load_calibration(o.calibration);
  in.depth = read_depth_input(o.depth, o.camera, config.depth);
  if (!config.height_map.background_path.empty()) {
    if (in.depth.source == "builtin") throw Error("--background", "needs --depth and --camera");
    config.height_map.background = std::make_shared<const Image<float>>(
        pipeline::load_depth(config.height_map.background_path, in.depth.camera, config.depth));
  }
  if (!config.segmentation.workspace_mask_path.empty()) {
    if (!config.segmentation.workspace.empty())
      throw Error("--workspace-mask", "give either --workspace or --workspace-mask");
    in.workspace_mask = pipeline::load_workspace_mask(config.segmentation.workspace_mask_path);
  }
  return in;
}

// Stage 4: grasps.json (reproducible to the byte), the overlay, the timings, and the maps.
void write_outputs(const GraspOptions& o, const PipelineConfig& config, const GraspInputs& in,
                   const pipeline::PipelineResult& r, const std::string& command_line) {
  namespace fs = std::filesystem;
  const fs::path out(o.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw Error(o.out, "cannot create output directory");
  if (in.depth.source == "builtin") {
    // Keep the scene's input beside its result, so the run can be repeated from files.
    pipeline::save_depth_png16(in.depth.depth_mm, in.depth.camera.depth_scale, (out / "depth.png").string());
    save_camera(in.depth.camera, (out / "camera.json").string());
  }
  nlohmann::json doc = pipeline::result_to_json(r, in.depth.camera, in.gripper, config, in.calibration);
  doc["fge_version"] = FGE_VERSION;
  doc["command"] = command_line;
  doc["input"] = {{"depth", in.depth.source},
                  {"camera", o.camera.empty() ? std::string("builtin") : o.camera},
                  {"gripper", in.gripper_path},
                  {"calibration", o.calibration.empty() ? std::string("identity") : o.calibration}};
  write_json(doc, out / "grasps.json");
  write_overlay(r, (out / "overlay.png").string());
  // Timings vary run to run, so they stay out of grasps.json.
  write_json({{"height_map_ms", r.times.height_map_ms},
              {"noise_ms", r.times.noise_ms},
              {"container_ms", r.times.container_ms},
              {"gripper_ms", r.times.gripper_ms},
              {"segmentation_ms", r.times.segmentation_ms},
              {"graspability_ms", r.times.graspability_ms},
              {"total_ms", r.times.total_ms}},
             out / "timing.json");
  if (!o.dump_maps.empty()) pipeline::write_candidate_maps(r, o.dump_maps);
}

void print_summary(const GraspOptions& o, const PipelineConfig& config, const GraspInputs& in,
                   const pipeline::PipelineResult& r) {
  const std::filesystem::path out(o.out);
  std::cout << "fge grasp: " << in.depth.source << " " << in.depth.depth_mm.width() << "x" << in.depth.depth_mm.height()
            << ", gripper " << in.gripper.name << " (" << r.gripper.orientations() << " orientations, " << r.pitch_mm
            << " mm/px), kernel " << config.graspability.kernel << ": " << r.segmentation.candidates.size()
            << " candidates, " << r.grasps.size() << " grasps in " << r.times.total_ms << " ms\n";
  for (const std::string& w : r.warnings) std::cout << "warning: " << w << "\n";
  std::cout << "workspace: " << r.workspace_source << "; heights from the " << r.height_map.reference << "\n";
  if (r.noise.valid)
    std::cout << "noise: sigma " << r.segmentation.noise_sigma_mm << " mm at " << r.pitch_mm * in.depth.camera.fx
              << " mm, quantisation step " << r.noise.quantisation_step_mm << " mm";
  else
    std::cout << "noise: not estimated (" << r.noise.message << ")";
  std::cout << "; tau " << r.segmentation.edge_threshold_mm << " mm, plane tolerance "
            << r.segmentation.plane_rms_tolerance_mm << " mm\n";
  if (r.specks.islands > 0)
    std::cout << "specks: " << r.specks.islands << " islands (" << r.specks.pixels
              << " px) in front of all around them became unmeasured\n";
  if (!r.grasps.empty()) {
    const pipeline::Grasp& g = r.grasps.front();
    std::cout << "best: pixel (" << g.x << ", " << g.y << "), theta " << g.theta << " rad, score " << g.score
              << ", sensor (" << g.pose.sensor_mm.x() << ", " << g.pose.sensor_mm.y() << ", " << g.pose.sensor_mm.z()
              << ") mm\n";
  }
  std::cout << "wrote " << (out / "grasps.json").string() << " and " << (out / "overlay.png").string();
  if (!o.dump_maps.empty()) std::cout << ", maps under " << o.dump_maps;
  std::cout << "\n";
}

void run_grasp(const GraspOptions& o, const std::string& command_line) {
  PipelineConfig config = grasp_config(o);
  GraspInputs in = load_inputs(o, config);
  // Stage 3: the pipeline (the maps only on request: the fast path records nothing).
  PipelineConfig run_config = config;
  run_config.graspability.record_maps = !o.dump_maps.empty();
  const pipeline::PipelineResult r = pipeline::run_pipeline(in.depth.depth_mm, in.depth.camera, in.gripper, run_config,
                                                            in.calibration, in.workspace_mask);
  write_outputs(o, config, in, r, command_line);
  print_summary(o, config, in, r);
}

// A flag bound to one field of the flag configuration (its default shown in --help), applied
// over the configuration file only when given.
template <class Field>
CLI::Option* config_flag(CLI::App* cmd, GraspOptions& o, const std::string& name, Field field, const std::string& help) {
  CLI::Option* opt = cmd->add_option(name, field(o.flags), help)->capture_default_str();
  o.overrides.push_back([opt, field, &o](PipelineConfig& config) {
    if (opt->count() > 0) field(config) = field(o.flags);
  });
  return opt;
}

}  // namespace

void add_grasp_command(CLI::App& app) {
  auto o = std::make_shared<GraspOptions>();
  std::string kernels, grippers;
  for (const auto& n : kernels::kernel_names()) kernels += (kernels.empty() ? "" : "|") + n;
  for (const auto& n : pipeline::gripper_type_names()) grippers += (grippers.empty() ? "" : ", ") + n;
  CLI::App* cmd = app.add_subcommand(
      "grasp",
      "Find ranked grasp poses on one depth map (the paper's method).\n"
      "Without --depth it runs on the built-in synthetic scene (boxes and cylinders on a floor).\n"
      "Writes DIR/grasps.json (ranked grasps with poses and the full configuration used) and\n"
      "DIR/overlay.png (height map, graspable poses in sky blue, best grasp outlined).");
  cmd->add_option("--depth", o->depth,
                  "Depth map: 16-bit PNG (x depth_scale mm), 8-bit PNG (see --range8), .npy float (see\n"
                  "--depth-unit) or uint16, float TIFF/EXR. 0 or NaN = no measurement.");
  cmd->add_option("--camera", o->camera,
                  "Intrinsics: BOP camera.json (fx, fy, cx, cy, width, height, depth_scale) or a 3x3 matrix text file");
  cmd->add_option("--gripper", o->gripper,
                  "Gripper description JSON (types: " + grippers +
                      "),\nor the name of a shipped one in grippers/ (two_finger, vacuum, three_finger_closing,\n"
                      "three_finger_opening, mask_pair)")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output directory")->required();
  cmd->add_option("--config", o->config,
                  "Pipeline configuration JSON (sections depth, height_map, segmentation, graspability); flags override it");
  cmd->add_option("--calibration", o->calibration,
                  "Hand-eye calibration JSON {R_sh, t_sh (mm), theta_offset (rad)}; identity by default");
  cmd->add_option("--workspace", o->workspace,
                  "Candidates only from: auto (default: the container found in the depth, else the whole\n"
                  "frame), full (the whole frame) or the rectangle x,y,w,h (px); everything still counts\n"
                  "for collisions");
  cmd->add_option("--workspace-mask", o->workspace_mask, "Candidates only where this PNG is non-zero (the bin's inside)");
  cmd->add_option("--background", o->background,
                  "Depth frame of the empty bin (same camera and format): heights are measured from it\n"
                  "where it has a measurement, so a tilted camera or sloped floor still works");
  cmd->add_option("--dump-maps", o->dump_maps,
                  "Also write every candidate's intermediate maps (W_t, W_c, T_i, C_i, graspable, G_i) here as\n"
                  ".npy arrays and false-colour PNGs, with an index maps.json (slower; results are the same)");

  GraspOptions& f = *o;
  using C = PipelineConfig;
  config_flag(cmd, f, "--kernel", [](C& c) -> auto& { return c.graspability.kernel; },
              "Count kernel: " + kernels + " (results never depend on it)");
  config_flag(cmd, f, "--orientations,-N", [](C& c) -> auto& { return c.graspability.orientations; },
              "N, orientations over the gripper's symmetry period");
  config_flag(cmd, f, "--candidates,-K", [](C& c) -> auto& { return c.segmentation.max_candidates; },
              "K, candidate segments kept, highest first");
  CLI::Option* depth_scale = config_flag(cmd, f, "--depth-scale", [](C& c) -> auto& { return c.depth.depth_scale; },
                                         "mm per unit of a 16-bit depth PNG (default: the camera file's depth_scale)");
  o->overrides.push_back([o = o.get(), depth_scale](C&) {
    if (depth_scale->count() > 0 && !(o->flags.depth.depth_scale > 0))
      throw Error("--depth-scale", "must be a positive number of mm per unit");
  });
  config_flag(cmd, f, "--depth-unit", [](C& c) -> auto& { return c.depth.float_unit; },
              "Unit of float depth (.npy, TIFF, EXR): m or mm");
  cmd->add_option("--range8", o->range8, "Working range near,far in mm of an 8-bit depth PNG (255 = near)")
      ->default_str((std::ostringstream{} << C{}.depth.range8.near_mm << "," << C{}.depth.range8.far_mm).str());
  o->overrides.push_back([o = o.get()](C& c) {
    if (!o->range8.empty()) c.depth.range8 = parse_range(o->range8);
  });
  config_flag(cmd, f, "--speck-max-px", [](C& c) -> auto& { return c.depth.speck_max_px; },
              "Junk specks: islands of at most this many pixels in front of all around them become\n"
              "unmeasured (0 = keep every pixel)");
  config_flag(cmd, f, "--speck-min-aspect", [](C& c) -> auto& { return c.depth.speck_min_aspect; },
              "Junk specks: how many of its own widths an island must stand in front of its surroundings");
  config_flag(cmd, f, "--reference-depth", [](C& c) -> auto& { return c.height_map.reference_depth_mm; },
              "Depth of the reference plane (bin floor), mm (0 = a high percentile of valid depth)");
  config_flag(cmd, f, "--working-distance", [](C& c) -> auto& { return c.working_distance_mm; },
              "Nominal distance for the pixel pitch, mm (0 = median valid depth)");
  cmd->add_option("--tau", o->tau,
                  "Edge threshold: height step between neighbours that separates segments, mm, or auto\n"
                  "(derived from the frame's noise, at least 2 mm)")
      ->default_str("auto");
  o->overrides.push_back([o = o.get()](C& c) {
    if (!o->tau.empty()) c.segmentation.edge_threshold_mm = pipeline::parse_auto(o->tau, "--tau");
  });
  config_flag(cmd, f, "--min-area", [](C& c) -> auto& { return c.segmentation.min_area_px; },
              "Smallest candidate segment, px");
  config_flag(cmd, f, "--sigma", [](C& c) -> auto& { return c.graspability.gaussian_sigma; },
              "Gaussian sigma of the graspability map, in --sigma-unit (0 = none)");
  cmd->add_option("--sigma-unit", o->sigma_unit,
                  "Unit of --sigma: px, mm (at the working pitch) or contact_width (a share of the gripper's\n"
                  "contact region along the closing direction: the two-finger opening, the pad diameter)")
      ->capture_default_str();
  o->overrides.push_back([o = o.get(), opt = cmd->get_option("--sigma-unit")](C& c) {
    if (opt->count() > 0) c.graspability.gaussian_sigma_unit = parse_sigma_unit(o->sigma_unit);
  });
  config_flag(cmd, f, "--contact-share", [](C& c) -> auto& { return c.graspability.contact_min_share; },
              "Multi-finger contact needs this share of the contact region filled, besides the gripper's\n"
              "contact_min_count (0 = the count alone; a vacuum pad ignores it)");
  config_flag(cmd, f, "--tie-tolerance", [](C& c) -> auto& { return c.graspability.tie_tolerance; },
              "Scores within this of the best are ties, resolved by distance to the segment's centroid");
  config_flag(cmd, f, "--threads", [](C& c) -> auto& { return c.graspability.threads; },
              "Candidates evaluated in parallel (results do not depend on it)");
  config_flag(cmd, f, "--kernel-threads", [](C& c) -> auto& { return c.graspability.kernel_threads; },
              "Threads inside one kernel call");
  cmd->callback([o]() { run_grasp(*o, invocation()); });
}

}  // namespace fge::cli
