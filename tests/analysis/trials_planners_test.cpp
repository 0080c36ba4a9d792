// The trial planners (analysis/trials_planners.h): the baselines' geometry, the registry, the
// external-command planner, and fge's grasps.json schema with its wrong-frame checks.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <nlohmann/json.hpp>

#include "fge/analysis/trials_planners.h"
#include "fge/core/error.h"
#include "fge/pipeline/grippers/two_finger.h"
#include "fge/pipeline/synthetic_scene.h"

namespace fge::analysis {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fge_trials_planners_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

pipeline::GripperDescription two_finger() {
  return pipeline::two_finger_gripper({.opening_mm = 24, .finger_width_mm = 10, .finger_thickness_mm = 5}, 8,
                                      "two_finger");
}

pipeline::PipelineConfig config() {
  pipeline::PipelineConfig c;
  c.graspability.kernel = "auto";
  return c;
}

// One 40 x 12 x 10 mm box at `phi` on the floor of a 320x240 frame.
pipeline::SyntheticScene box_scene(double phi) {
  pipeline::SyntheticScene s;
  s.camera = pipeline::default_camera();
  s.camera.width = 320, s.camera.height = 240, s.camera.cx = 159.5, s.camera.cy = 119.5;
  s.objects = {{pipeline::SyntheticObject::Kind::box, 0, 0, 40, 12, 10, 0, phi}};
  return s;
}

TEST(MinorAxis, Of_a_rotated_bar_is_across_it) {
  for (int k = 0; k < 12; ++k) {
    const double phi = std::numbers::pi * k / 12;
    Image<std::int32_t> labels(200, 200, 0);
    for (int y = 0; y < 200; ++y)
      for (int x = 0; x < 200; ++x) {
        // Image direction of phi (counter-clockwise as displayed): (cos phi, -sin phi).
        const double u = (x - 100) * std::cos(phi) - (y - 100) * std::sin(phi);
        const double v = (x - 100) * std::sin(phi) + (y - 100) * std::cos(phi);
        if (std::abs(u) < 60 && std::abs(v) < 10) labels(x, y) = 7;
      }
    const double theta = minor_axis_theta(labels, 7, {0, 0, 200, 200});
    double d = std::fmod(std::abs(theta - (phi + std::numbers::pi / 2)), std::numbers::pi);
    d = std::min(d, std::numbers::pi - d);
    EXPECT_LT(d, 0.02) << "bar at " << phi << ", minor axis " << theta;
    EXPECT_GE(theta, 0.0);
    EXPECT_LT(theta, std::numbers::pi);
  }
}

TEST(Planners, Registry_names_and_bad_names) {
  EXPECT_EQ(planner_names(), (std::vector<std::string>{"fge", "random", "highest", "command"}));
  PlannerSpec spec;
  spec.name = "gqcnn";
  try {
    spec.validate();
    FAIL() << "unknown planner accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown planner"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("fge, random, highest"), std::string::npos) << e.what();
  }
  spec.name = "command";
  spec.command = "my_planner {depth} {out}";
  EXPECT_THROW(spec.validate(), Error);  // no {camera}
  spec.command.clear();
  EXPECT_THROW(spec.validate(), Error);
  spec.name = "fge";
  spec.command = "x {depth} {camera} {out}";
  EXPECT_THROW(spec.validate(), Error);  // a command is its own planner
}

TEST(Planners, Highest_takes_the_top_and_closes_across_the_bar) {
  const double phi = 0.3;
  pipeline::SyntheticScene s = box_scene(phi);
  // A wedge: its high end is the highest point.
  s.objects = {{pipeline::SyntheticObject::Kind::wedge, 0, 0, 40, 12, 6, 14, phi}};
  const Image<float> depth = pipeline::render_depth(s);
  auto planner = make_planner({.name = "highest"}, two_finger(), config());
  const PlannerOutput out = planner->plan({&depth, s.camera, nullptr, 1, "wedge"});
  ASSERT_TRUE(out.grasp);
  float nearest = 1e9f;
  for (int y = 0; y < depth.height(); ++y)
    for (int x = 0; x < depth.width(); ++x) nearest = std::min(nearest, depth(x, y));
  // The very top row is an edge (its step to the floor exceeds tau), so the highest candidate
  // pixel lies one row (0.12 mm of slope) below the wedge's top.
  EXPECT_NEAR(depth(out.grasp->x, out.grasp->y), nearest, 0.25);
  double d = std::fmod(std::abs(out.grasp->theta - (phi + std::numbers::pi / 2)), std::numbers::pi);
  EXPECT_LT(std::min(d, std::numbers::pi - d), 0.05);
  // The pipeline's depth rule: d_eff = clamp(h - 2 mm, 0, d), h = the segment's lowest height (6 mm).
  EXPECT_NEAR(out.grasp->depth_below_surface_mm, 4.0, 0.3);
  // And fge's fingertip level (pipeline::grasp_depth): h - d_eff, 2 mm above the floor, not d_eff
  // below the top it grasps at (14 mm up, which left the tips 10 mm up).
  EXPECT_EQ(out.grasp->depth_source, "surface height");
  EXPECT_NEAR(out.grasp->depth_mm + out.grasp->depth_below_surface_mm, s.floor_depth_mm - 2.0, 0.3);
}

TEST(Planners, Random_is_a_pixel_of_a_candidate_and_follows_its_key) {
  const pipeline::SyntheticScene s = pipeline::builtin_scene();
  const Image<float> depth = pipeline::render_depth(s);
  auto planner = make_planner({.name = "random"}, two_finger(), config());
  std::vector<std::pair<int, int>> seen;
  for (std::uint64_t key = 1; key <= 20; ++key) {
    const PlannerOutput a = planner->plan({&depth, s.camera, nullptr, key, "builtin"});
    const PlannerOutput b = planner->plan({&depth, s.camera, nullptr, key, "builtin"});
    ASSERT_TRUE(a.grasp && b.grasp);
    EXPECT_EQ(a.grasp->x, b.grasp->x);
    EXPECT_EQ(a.grasp->theta, b.grasp->theta);
    EXPECT_GE(a.grasp->theta, 0.0);
    EXPECT_LT(a.grasp->theta, std::numbers::pi);
    EXPECT_LT(depth(a.grasp->x, a.grasp->y), 349.0f) << "on the floor";
    seen.emplace_back(a.grasp->x, a.grasp->y);
  }
  std::sort(seen.begin(), seen.end());
  EXPECT_GT(std::unique(seen.begin(), seen.end()) - seen.begin(), 10);
}

TEST(Planners, Fge_is_the_pipeline_best_grasp) {
  const pipeline::SyntheticScene s = pipeline::builtin_scene();
  const Image<float> depth = pipeline::render_depth(s);
  const pipeline::PipelineResult r = pipeline::run_pipeline(depth, s.camera, two_finger(), config());
  auto planner = make_planner({.name = "fge"}, two_finger(), config());
  const PlannerOutput out = planner->plan({&depth, s.camera, nullptr, 0, "builtin"});
  ASSERT_TRUE(out.grasp);
  EXPECT_EQ(out.grasp->x, r.grasps.front().x);
  EXPECT_EQ(out.grasp->y, r.grasps.front().y);
  EXPECT_EQ(out.grasp->theta, r.grasps.front().theta);
}

// A grasps.json as `fge grasp` writes it (the fields the reader needs and a few it ignores).
nlohmann::json grasps_doc(const CameraIntrinsics& camera, const std::string& depth_path, int x, int y) {
  return {{"fge_version", "0.1.0"},
          {"command", "fge grasp ..."},
          {"input", {{"depth", depth_path}, {"camera", "camera.json"}, {"gripper", "two_finger"}, {"calibration", "identity"}}},
          {"camera", to_json(camera)},
          {"pitch_mm", 0.58},
          {"grasps",
           {{{"rank", 1},
             {"score", 0.9},
             {"pixel", {x, y}},
             {"orientation", 2},
             {"theta_rad", std::numbers::pi / 4},
             {"candidate", 0},
             {"depth_mm", 340.0},
             {"depth_source", "pixel"},
             {"depth_below_surface_mm", 8.0},
             {"yaw_rad", std::numbers::pi / 4}}}}};
}

TEST(GraspsFile, Reads_fge_schema_and_checks_the_frame) {
  const CameraIntrinsics camera = box_scene(0).camera;
  const GraspsFile f = grasps_file_from_json(grasps_doc(camera, "data/test/000003/depth/000000.png", 100, 80), "g.json");
  ASSERT_EQ(f.grasps.size(), 1u);
  EXPECT_EQ(f.grasps[0].x, 100);
  EXPECT_EQ(f.grasps[0].y, 80);
  EXPECT_DOUBLE_EQ(f.grasps[0].theta, std::numbers::pi / 4);
  EXPECT_DOUBLE_EQ(f.grasps[0].depth_below_surface_mm, 8.0);
  EXPECT_NO_THROW(check_grasps_frame(f, camera, "000003/depth/000000.png", "g.json"));

  auto message = [&](const GraspsFile& file, const CameraIntrinsics& cam, const std::string& suffix) {
    try {
      check_grasps_frame(file, cam, suffix, "g.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // Planned on another scene's depth file.
  EXPECT_NE(message(f, camera, "000004/depth/000000.png").find("wrong frame"), std::string::npos);
  // Another camera.
  CameraIntrinsics other = camera;
  other.fx += 1;
  EXPECT_NE(message(f, other, "").find("wrong frame"), std::string::npos);
  other = camera;
  other.width = 640;
  EXPECT_NE(message(f, other, "").find("wrong frame"), std::string::npos);
  // A pixel outside the image.
  const GraspsFile outside = grasps_file_from_json(grasps_doc(camera, "", 320, 10), "g.json");
  EXPECT_NE(message(outside, camera, "").find("outside"), std::string::npos);
}

TEST(GraspsFile, Bad_files_are_errors_naming_the_key) {
  const CameraIntrinsics camera = box_scene(0).camera;
  auto error_of = [&](nlohmann::json j) {
    try {
      grasps_file_from_json(j, "g.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  nlohmann::json j = grasps_doc(camera, "", 10, 10);
  j["grasps"][0].erase("theta_rad");
  EXPECT_NE(error_of(j).find("theta_rad"), std::string::npos);
  j = grasps_doc(camera, "", 10, 10);
  j["grasps"][0]["thetta"] = 1.0;
  EXPECT_NE(error_of(j).find("thetta"), std::string::npos);
  j = grasps_doc(camera, "", 10, 10);
  j["grasps"][0]["pixel"] = {10.5, 3};
  EXPECT_NE(error_of(j).find("pixel"), std::string::npos);
  j = grasps_doc(camera, "", 10, 10);
  j["grasps"][0]["depth_mm"] = -3;
  EXPECT_NE(error_of(j).find("depth_mm"), std::string::npos);
  j = grasps_doc(camera, "", 10, 10);
  j.erase("grasps");
  EXPECT_NE(error_of(j).find("grasps"), std::string::npos);
  j = grasps_doc(camera, "", 10, 10);
  j["extra"] = 1;
  EXPECT_NE(error_of(j).find("extra"), std::string::npos);
  EXPECT_THROW(read_grasps_file("/nonexistent/grasps.json"), Error);
}

TEST(GraspsFile, Reads_every_key_fge_grasp_writes) {
  // The document `fge grasp` writes (pipeline::result_to_json plus the invocation keys), read back.
  const pipeline::SyntheticScene scene = pipeline::builtin_scene();
  const Image<float> depth = pipeline::render_depth(scene);
  const pipeline::PipelineResult r = pipeline::run_pipeline(depth, scene.camera, two_finger(), config());
  ASSERT_FALSE(r.grasps.empty());
  nlohmann::json doc = pipeline::result_to_json(r, scene.camera, two_finger(), config(), {});
  doc["fge_version"] = "test";
  doc["command"] = "fge grasp";
  doc["input"] = {{"depth", "builtin"}, {"camera", "builtin"}, {"gripper", "two_finger"}, {"calibration", "identity"}};
  const GraspsFile f = grasps_file_from_json(doc, "grasps.json");
  ASSERT_EQ(f.grasps.size(), r.grasps.size());
  for (std::size_t k = 0; k < r.grasps.size(); ++k) {
    EXPECT_EQ(f.grasps[k].x, r.grasps[k].x);
    EXPECT_EQ(f.grasps[k].y, r.grasps[k].y);
    EXPECT_EQ(f.grasps[k].theta, r.grasps[k].theta);
    EXPECT_EQ(f.grasps[k].depth_mm, r.grasps[k].depth_mm);
  }
}

TEST(CommandPlanner, Runs_the_process_and_reads_its_grasps) {
  const fs::path dir = scratch("command");
  const pipeline::SyntheticScene s = box_scene(0.2);
  const Image<float> depth = pipeline::render_depth(s);
  // A "planner" that answers with a prepared file after checking its inputs exist.
  const fs::path answer = dir / "answer.json";
  std::ofstream(answer) << grasps_doc(s.camera, "", 150, 110).dump();
  PlannerSpec spec{.name = "command",
                   .command = "test -s {depth} && test -s {camera} && cp '" + answer.string() + "' {out}/grasps.json",
                   .work_dir = (dir / "work").string()};
  auto planner = make_planner(spec, two_finger(), config(), 3);
  const PlannerOutput out = planner->plan({&depth, s.camera, nullptr, 0, "frame 0"});
  ASSERT_TRUE(out.grasp);
  EXPECT_EQ(out.grasp->x, 150);
  EXPECT_TRUE(fs::is_directory(dir / "work" / "worker_3"));

  // A failing planner: its exit status and last line of output in the error.
  spec.command = "echo 'model not found' >&2; exit 3 # {depth} {camera} {out}";
  auto failing = make_planner(spec, two_finger(), config());
  try {
    failing->plan({&depth, s.camera, nullptr, 0, "frame 0"});
    FAIL() << "a failing planner passed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("exit status 3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("model not found"), std::string::npos) << e.what();
  }
  // A planner that writes nothing.
  spec.command = "true {depth} {camera} {out}";
  auto silent = make_planner(spec, two_finger(), config());
  EXPECT_THROW(silent->plan({&depth, s.camera, nullptr, 0, "frame 0"}), Error);
  // A planner answering for another camera.
  pipeline::SyntheticScene other = s;
  other.camera.fx += 5;
  std::ofstream(answer) << grasps_doc(other.camera, "", 150, 110).dump();
  spec.command = "cp '" + answer.string() + "' {out}/grasps.json # {depth} {camera}";
  auto wrong = make_planner(spec, two_finger(), config());
  EXPECT_THROW(wrong->plan({&depth, s.camera, nullptr, 0, "frame 0"}), Error);
  fs::remove_all(dir.parent_path());
}

}  // namespace
}  // namespace fge::analysis
