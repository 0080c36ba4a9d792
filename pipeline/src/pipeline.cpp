#include "fge/pipeline/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/core/stats.h"

namespace fge::pipeline {
namespace {

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

nlohmann::json to_json(const PipelineConfig& c) {
  return {{"depth", to_json(c.depth)},
          {"height_map", to_json(c.height_map)},
          {"noise", to_json(c.noise)},
          {"container", to_json(c.container)},
          {"segmentation", to_json(c.segmentation)},
          {"graspability", to_json(c.graspability)},
          {"working_distance_mm", c.working_distance_mm}};
}

void from_json(const nlohmann::json& j, PipelineConfig& c, const std::string& source) {
  json::ObjectReader r(j, source);
  if (const auto* v = r.find("depth")) from_json(*v, c.depth, source);
  if (const auto* v = r.find("height_map")) from_json(*v, c.height_map, source);
  if (const auto* v = r.find("noise")) from_json(*v, c.noise, source);
  if (const auto* v = r.find("container")) from_json(*v, c.container, source);
  if (const auto* v = r.find("segmentation")) from_json(*v, c.segmentation, source);
  if (const auto* v = r.find("graspability")) from_json(*v, c.graspability, source);
  r.read("working_distance_mm", c.working_distance_mm);
  r.finish();
}

PipelineConfig load_pipeline_config(const std::string& path) {
  PipelineConfig c;
  from_json(json::read_file(path), c, path);
  return c;
}

void validate(const PipelineConfig& c) {
  if (!std::isfinite(c.working_distance_mm) || c.working_distance_mm < 0)
    throw Error("--working-distance", "must be a positive distance in mm (or 0 for the median depth)");
  if (!std::isfinite(c.height_map.reference_depth_mm) || c.height_map.reference_depth_mm < 0)
    throw Error("--reference-depth", "must be a positive depth in mm (or 0 to estimate it)");
  if (!(c.height_map.reference_percentile >= 0 && c.height_map.reference_percentile <= 100))
    throw Error("--reference-percentile", "must lie in [0, 100]");
  if (!(c.depth.depth_scale >= 0) || !std::isfinite(c.depth.depth_scale))
    throw Error("--depth-scale", "must be a positive number of mm per unit");
  if (c.depth.float_unit != "m" && c.depth.float_unit != "mm")
    throw Error("--depth-unit", "must be m or mm, not \"" + c.depth.float_unit + "\"");
  if (c.depth.speck_max_px < 0) throw Error("--speck-max-px", "must be a number of pixels >= 0 (0 = no speck filter)");
  if (!(c.depth.speck_min_aspect > 0) || !std::isfinite(c.depth.speck_min_aspect))
    throw Error("--speck-min-aspect", "must be a positive ratio of a speck's step to its width");
  validate(c.noise);
  validate(c.container);
  validate(c.segmentation);
  validate(c.graspability);
}

Image<std::uint8_t> load_workspace_mask(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw Error(path, "workspace mask file does not exist");
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    throw Error(path, std::string("cannot decode workspace mask: ") + e.what());
  }
  if (m.empty()) throw Error(path, "cannot decode workspace mask (corrupt, truncated or not an image)");
  Image<std::uint8_t> mask(m.cols, m.rows);
  int inside = 0;
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) inside += mask(x, y) = m.at<std::uint8_t>(y, x) ? 1 : 0;
  if (inside == 0) throw Error(path, "workspace mask is empty (no non-zero pixel)");
  return mask;
}

GraspDepth grasp_depth(const Image<float>& depth_mm, const HeightMap& map, const Candidate& candidate,
                       const GripperModel& gripper, const kernels::Mask& contact, int x, int y) {
  if (counts_collision(gripper)) return {map.model.depth_at(x, y, candidate.surface_height_mm), "surface height"};
  const float h = static_cast<float>(candidate.surface_height_mm);  // as threshold_contact compares
  const float top = static_cast<float>(candidate.top_height_mm);
  const int ax = contact.width() / 2, ay = contact.height() / 2;
  std::vector<double> depths;
  for (int v = 0; v < contact.height(); ++v)
    for (int u = 0; u < contact.width(); ++u) {
      const int px = x + u - ax, py = y + v - ay;
      if (!contact(u, v) || px < 0 || py < 0 || px >= map.height.width() || py >= map.height.height()) continue;
      if (map.valid(px, py) && map.height(px, py) >= h && map.height(px, py) <= top) depths.push_back(depth_mm(px, py));
    }
  if (!depths.empty()) return {median(std::move(depths)), "contact region"};
  return {map.model.depth_at(x, y, candidate.height_at(x, y)), "surface fit"};
}

std::vector<Grasp> rank_grasps(const std::vector<CandidateGrasp>& candidates, const Segmentation& segmentation,
                               const Image<float>& depth_mm, const HeightMap& map, const GripperModel& gripper,
                               const CameraIntrinsics& camera, const HandEyeCalibration& calibration) {
  std::vector<Grasp> grasps;
  for (const CandidateGrasp& c : candidates) {
    if (!c.found) continue;
    Grasp g;
    g.score = c.score;
    g.x = c.x;
    g.y = c.y;
    g.orientation = c.orientation;
    g.theta = c.theta;
    g.candidate = c.candidate;
    GraspDepth z = grasp_depth(depth_mm, map, segmentation.candidates.at(c.candidate), gripper,
                               gripper.contact.at(c.orientation), c.x, c.y);
    g.depth_mm = z.depth_mm;
    g.depth_source = std::move(z.source);
    g.depth_below_surface_mm = c.depth_below_surface_mm;
    g.pose = grasp_pose(g.x, g.y, g.theta, g.depth_mm, c.depth_below_surface_mm, camera, calibration);
    grasps.push_back(g);
  }
  std::stable_sort(grasps.begin(), grasps.end(), [](const Grasp& a, const Grasp& b) {
    if (a.score != b.score) return a.score > b.score;
    return a.candidate < b.candidate;
  });
  for (std::size_t k = 0; k < grasps.size(); ++k) grasps[k].rank = static_cast<int>(k) + 1;
  return grasps;
}

struct GraspPlanner::State {
  GripperDescription gripper;
  PipelineConfig config;
  HandEyeCalibration calibration;
  PipelineResult result;
  HeightMapScratch height_scratch;
  NoiseScratch noise_scratch;
  SpeckScratch speck_scratch;
  Image<float> despecked;  // the frame less its specks (when it has any)
  ContainerScratch container_scratch;
  Image<std::uint8_t> container_inside;
  SegmentationScratch segmentation_scratch;
  // Prepared for result.gripper (at model_pitch) and evaluator_size; null until the first frame.
  std::unique_ptr<GraspabilityEvaluator> evaluator;
  double model_pitch = 0.0;
  Size evaluator_size{};
};

GraspPlanner::GraspPlanner(const GripperDescription& gripper, const PipelineConfig& config,
                           const HandEyeCalibration& calibration)
    : state_(std::make_unique<State>()) {
  validate(config);
  state_->gripper = gripper;
  state_->config = config;
  state_->calibration = calibration;
}

GraspPlanner::~GraspPlanner() = default;

const PipelineResult& GraspPlanner::result() const { return state_->result; }
const PipelineConfig& GraspPlanner::config() const { return state_->config; }

PipelineResult GraspPlanner::release() {
  PipelineResult out = std::move(state_->result);
  state_->result = PipelineResult{};
  // The evaluator stays valid for its pitch, but the model it was built from moved out with the
  // result: rebuild both next time.
  state_->evaluator.reset();
  return out;
}

const PipelineResult& GraspPlanner::plan(const Image<float>& depth_mm_in, const CameraIntrinsics& camera_in,
                                         const Image<std::uint8_t>& workspace_mask) {
  const auto t0 = std::chrono::steady_clock::now();
  State& s = *state_;
  const PipelineConfig& config = s.config;
  PipelineResult& r = s.result;
  if (depth_mm_in.empty()) throw Error("depth", "image has no pixels");
  CameraIntrinsics camera = camera_in;
  if (camera.width == 0 && camera.height == 0) {
    camera.width = depth_mm_in.width();
    camera.height = depth_mm_in.height();
  }
  if (camera.width != depth_mm_in.width() || camera.height != depth_mm_in.height())
    throw Error("depth", "image is " + std::to_string(depth_mm_in.width()) + "x" + std::to_string(depth_mm_in.height()) +
                             " but the camera is " + std::to_string(camera.width) + "x" + std::to_string(camera.height));
  r.times = {};

  // The noise, when something derives from it: an auto tolerance or the container search. Measured
  // on the frame as it came (the speck filter's continuity derives from it).
  auto t = std::chrono::steady_clock::now();
  const bool search_container =
      workspace_mask.empty() && config.segmentation.workspace.empty() && config.segmentation.workspace_auto;
  if (search_container || !config.segmentation.edge_threshold_mm || !config.segmentation.plane_rms_tolerance_mm ||
      !config.graspability.vacuum_max_plane_rms_mm) {
    estimate_noise(depth_mm_in, camera, config.noise, r.noise, s.noise_scratch);
  } else {
    r.noise = NoiseEstimate{};
    r.noise.message = "not needed: every tolerance is fixed and the workspace is given";
  }
  r.times.noise_ms = elapsed_ms(t);

  // Junk specks become unmeasured, once, for every later stage (specks.h). The continuity is tau,
  // fixed or by its auto rule at the noisiest depth (a larger continuity only joins more pixels
  // into one region, and the step rule still decides).
  t = std::chrono::steady_clock::now();
  {
    double sigma = 0.0;
    if (r.noise.valid)
      for (const NoiseBin& b : r.noise.bins) sigma = std::max(sigma, r.noise.sigma_at(b.depth_mm));
    const double continuity = config.segmentation.edge_threshold_mm.value_or(
        auto_edge_threshold_mm(sigma, r.noise.valid ? r.noise.quantisation_step_mm : 0.0));
    r.specks = find_specks(depth_mm_in, camera, config.depth.speck_max_px, config.depth.speck_min_aspect, continuity,
                           s.speck_scratch);
  }
  const bool despecked = !s.speck_scratch.removed.empty();
  if (despecked) {
    s.despecked = depth_mm_in;
    for (int i : s.speck_scratch.removed) s.despecked.data()[i] = 0.0f;
  }
  const Image<float>& depth_mm = despecked ? s.despecked : depth_mm_in;
  make_height_map(depth_mm, config.height_map, r.height_map, s.height_scratch);
  // load_depth's plausibility rule for files, for every frame: depth in metres (or a 16-bit frame
  // decoded with the wrong scale) would otherwise be planned on as millimetres.
  if (r.height_map.median_depth_mm < 1.0 || r.height_map.median_depth_mm > 100000.0)
    throw Error("depth", "median valid depth is " + std::to_string(r.height_map.median_depth_mm) +
                             " mm, which is implausible: depth must be in mm (metres? multiply by 1000; 16-bit? "
                             "check the depth scale)");
  r.times.height_map_ms = elapsed_ms(t);  // the speck filter included
  r.warnings.clear();
  {
    const double pixels = static_cast<double>(depth_mm.width()) * depth_mm.height();
    const double invalid = 1.0 - r.height_map.valid_count / pixels;
    if (invalid >= 0.9)
      r.warnings.push_back(std::to_string(static_cast<int>(std::lround(100 * invalid))) +
                           " % of the pixels have no measurement: the sensor saw little (out of its working range, "
                           "dark or specular material), or the depth unit or scale is wrong");
  }

  // The workspace: given (mask, rectangle), the whole image, or the container found in the frame.
  t = std::chrono::steady_clock::now();
  const Image<std::uint8_t>* workspace = &workspace_mask;
  r.container = Container{};
  if (!workspace_mask.empty()) {
    r.workspace_source = "mask";
  } else if (!config.segmentation.workspace.empty()) {
    r.workspace_source = "rectangle";
  } else if (!search_container) {
    r.workspace_source = "full";
  } else {
    find_container(s.noise_scratch.patches, r.noise.sigma_at(r.height_map.median_depth_mm), config.container,
                   r.container, s.container_scratch);
    if (r.container.found) {
      container_inside(depth_mm, camera, r.container, config.container, s.container_inside, s.container_scratch);
      workspace = &s.container_inside;
      r.workspace_source = "container";
      // Heights above the fitted floor (an oblique camera needs no background frame); a
      // background frame, when given, still wins.
      if (!config.height_map.background)
        heights_from_plane(depth_mm, camera, r.container.floor.normal, r.container.floor.offset, r.height_map);
    } else {
      r.workspace_source = "full (" + r.container.message + ")";
    }
  }
  r.times.container_ms = elapsed_ms(t);

  t = std::chrono::steady_clock::now();
  const double z_nominal = config.working_distance_mm > 0 ? config.working_distance_mm : r.height_map.median_depth_mm;
  r.pitch_mm = z_nominal / camera.fx;
  // The model depends only on (gripper, pitch, N): reuse it while the pitch is bit-identical.
  if (!s.evaluator || r.pitch_mm != s.model_pitch) {
    s.evaluator.reset();
    r.gripper = build_gripper_model(s.gripper, r.pitch_mm, config.graspability.orientations);
    s.model_pitch = r.pitch_mm;
  }
  const int mask_side = r.gripper.radius_px() * 2 + 1;
  if (mask_side > depth_mm.width() || mask_side > depth_mm.height())
    throw Error("gripper", "its masks (" + std::to_string(mask_side) + " px across at " + std::to_string(r.pitch_mm) +
                               " mm/px) are larger than the " + std::to_string(depth_mm.width()) + "x" +
                               std::to_string(depth_mm.height()) + " image");
  r.times.gripper_ms = elapsed_ms(t);

  t = std::chrono::steady_clock::now();
  segment(r.height_map, config.segmentation, *workspace, r.pitch_mm, r.segmentation, s.segmentation_scratch,
          &r.noise, z_nominal);
  r.times.segmentation_ms = elapsed_ms(t);

  t = std::chrono::steady_clock::now();
  if (!s.evaluator || !(s.evaluator_size == depth_mm.size())) {
    s.evaluator.reset();
    s.evaluator = std::make_unique<GraspabilityEvaluator>(r.gripper, depth_mm.size(), config.graspability);
    s.evaluator_size = depth_mm.size();
  }
  r.gaussian_sigma_px = s.evaluator->sigma_px();
  s.evaluator->evaluate(r.height_map, r.segmentation, r.candidates);
  r.grasps = rank_grasps(r.candidates, r.segmentation, depth_mm, r.height_map, r.gripper, camera, s.calibration);
  r.times.graspability_ms = elapsed_ms(t);
  r.times.total_ms = elapsed_ms(t0);
  return r;
}

PipelineResult run_pipeline(const Image<float>& depth_mm, const CameraIntrinsics& camera,
                            const GripperDescription& gripper, const PipelineConfig& config,
                            const HandEyeCalibration& calibration, const Image<std::uint8_t>& workspace_mask) {
  // The input checks come before the configuration's, as they always have.
  if (depth_mm.empty()) throw Error("depth", "image has no pixels");
  if (!(camera.width == 0 && camera.height == 0) &&
      (camera.width != depth_mm.width() || camera.height != depth_mm.height()))
    throw Error("depth", "image is " + std::to_string(depth_mm.width()) + "x" + std::to_string(depth_mm.height()) +
                             " but the camera is " + std::to_string(camera.width) + "x" + std::to_string(camera.height));
  GraspPlanner planner(gripper, config, calibration);
  planner.plan(depth_mm, camera, workspace_mask);
  return planner.release();
}

nlohmann::json grasps_to_json(const std::vector<Grasp>& grasps) {
  nlohmann::json out = nlohmann::json::array();
  for (const Grasp& g : grasps) {
    nlohmann::json rot = nlohmann::json::array();
    for (int i = 0; i < 3; ++i)
      rot.push_back({g.pose.world_rotation(i, 0), g.pose.world_rotation(i, 1), g.pose.world_rotation(i, 2)});
    out.push_back({{"rank", g.rank},
                   {"score", g.score},
                   {"pixel", {g.x, g.y}},
                   {"orientation", g.orientation},
                   {"theta_rad", g.theta},
                   {"candidate", g.candidate},
                   {"depth_mm", g.depth_mm},
                   {"depth_source", g.depth_source},
                   {"depth_below_surface_mm", g.depth_below_surface_mm},
                   {"sensor_position_mm", {g.pose.sensor_mm.x(), g.pose.sensor_mm.y(), g.pose.sensor_mm.z()}},
                   {"world_position_mm", {g.pose.world_mm.x(), g.pose.world_mm.y(), g.pose.world_mm.z()}},
                   {"world_rotation", rot},
                   {"yaw_rad", g.pose.yaw_rad}});
  }
  return out;
}

nlohmann::json candidates_to_json(const PipelineResult& r, const PipelineConfig& config) {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t k = 0; k < r.segmentation.candidates.size(); ++k) {
    const Candidate& c = r.segmentation.candidates[k];
    const CandidateGrasp& g = r.candidates[k];
    out.push_back({{"id", c.id},
                   {"area_px", c.area_px},
                   {"bounds", {c.bounds.x, c.bounds.y, c.bounds.width, c.bounds.height}},
                   {"centroid", {c.centroid.x(), c.centroid.y()}},
                   {"mean_height_mm", c.mean_height_mm},
                   {"surface_height_mm", c.surface_height_mm},
                   {"top_height_mm", c.top_height_mm},
                   {"fit", c.fit == SurfaceFit::plane ? "plane" : "quadric"},
                   {"plane_rms_mm", c.plane_rms_mm},
                   {"fit_rms_mm", c.fit_rms_mm},
                   {"tilt_deg", c.tilt_deg},
                   {"noise_sigma_mm", c.noise_sigma_mm},
                   {"vacuum_max_plane_rms_mm", vacuum_flatness_limit_mm(config.graspability, c)},
                   {"graspable", g.found},
                   {"skipped", g.skipped},
                   {"score", g.score}});
  }
  return out;
}

nlohmann::json result_to_json(const PipelineResult& r, const CameraIntrinsics& camera,
                              const GripperDescription& gripper, const PipelineConfig& config,
                              const HandEyeCalibration& calibration) {
  nlohmann::json doc;
  doc["camera"] = to_json(camera);
  doc["gripper"] = to_json(gripper);
  doc["pitch_mm"] = r.pitch_mm;
  doc["gaussian_sigma_px"] = r.gaussian_sigma_px;
  doc["orientations"] = r.gripper.orientations();
  doc["config"] = to_json(config);
  doc["calibration"] = to_json(calibration);
  doc["reference_depth_mm"] = r.height_map.reference_depth_mm;
  doc["valid_pixels"] = r.height_map.valid_count;
  doc["regions"] = r.segmentation.region_count;
  doc["workspace"] = r.workspace_source;
  doc["warnings"] = r.warnings;
  // The inside's extent, for readers (the region itself is outlined in the overlay).
  const Rect& b = r.segmentation.workspace_bounds;
  doc["workspace_pixels"] = r.segmentation.workspace_pixels;
  doc["workspace_bounds"] =
      r.segmentation.workspace_pixels ? nlohmann::json{b.x, b.y, b.width, b.height} : nlohmann::json(nullptr);
  doc["container"] = to_json(r.container);
  doc["height_reference"] = r.height_map.reference;
  // The frame's noise and what the auto tolerances became ("auto" = derived from it).
  doc["noise"] = to_json(r.noise);
  doc["specks"] = to_json(r.specks);
  auto used = [](const AutoMm& configured, double value) {
    return nlohmann::json{{"value", value}, {"source", configured ? "fixed" : "auto"}};
  };
  doc["front_end"] = {
      {"noise_sigma_mm", r.segmentation.noise_sigma_mm},
      {"edge_threshold_mm", used(config.segmentation.edge_threshold_mm, r.segmentation.edge_threshold_mm)},
      {"plane_rms_tolerance_mm", used(config.segmentation.plane_rms_tolerance_mm, r.segmentation.plane_rms_tolerance_mm)},
      {"vacuum_max_plane_rms_mm",
       used(config.graspability.vacuum_max_plane_rms_mm,
            config.graspability.vacuum_max_plane_rms_mm.value_or(auto_vacuum_flatness_mm(r.segmentation.noise_sigma_mm)))}};
  doc["candidates"] = candidates_to_json(r, config);
  doc["grasps"] = grasps_to_json(r.grasps);
  return doc;
}

}  // namespace fge::pipeline
