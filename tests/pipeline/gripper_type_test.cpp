// A new gripper type is one unit plus one registration line: this file defines a test-only
// "dual_pad" vacuum gripper (two suction pads side by side) outside the library, registers it,
// and shows that JSON, validation, masks, outlines, the record in grasps.json and the whole
// pipeline all work for it without a change anywhere else.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/pipeline/gripper_type.h"
#include "fge/pipeline/pipeline.h"
#include "fge/pipeline/synthetic_scene.h"
#include "support/error_of.h"

namespace fge::pipeline {
namespace {

// Two pads of pad_diameter_mm, their centres pad_spacing_mm apart along the closing axis gx.
struct DualPadDimensions {
  double pad_diameter_mm = 0.0;
  double pad_spacing_mm = 0.0;
};

class DualPad final : public GripperType {
 public:
  std::string_view name() const override { return "dual_pad"; }
  TargetFunction default_target(const json::ObjectReader&) const override { return TargetFunction::vacuum; }
  void read(json::ObjectReader& r, const std::string&, GripperDescription& g) const override {
    DualPadDimensions d;
    r.read("depth_mm", g.depth_mm).require("pad_diameter_mm", d.pad_diameter_mm).require("pad_spacing_mm", d.pad_spacing_mm);
    g.set_parameters(std::move(d));
  }
  void write(const GripperDescription& g, nlohmann::json& out) const override {
    const auto& d = g.parameters_as<DualPadDimensions>();
    out["depth_mm"] = g.depth_mm;
    out["pad_diameter_mm"] = d.pad_diameter_mm;
    out["pad_spacing_mm"] = d.pad_spacing_mm;
  }
  void validate(const GripperDescription& g, const std::string& source) const override {
    require_target(g, TargetFunction::vacuum, source);
    const auto& d = g.parameters_as<DualPadDimensions>();
    require_positive_mm(d.pad_diameter_mm, "pad_diameter_mm", source);
    require_positive_mm(d.pad_spacing_mm, "pad_spacing_mm", source);
    if (!(d.pad_spacing_mm >= d.pad_diameter_mm))
      throw Error(json::describe(source, "pad_spacing_mm"), "the pads overlap (spacing below the diameter)");
  }
  double default_period(const GripperDescription&) const override { return std::numbers::pi; }
  GripperRegions regions(const GripperDescription& g) const override {
    const auto& d = g.parameters_as<DualPadDimensions>();
    GripperRegions r;
    for (double side : {-0.5, 0.5}) r.contact.push_back(GripperShape::disk(d.pad_diameter_mm / 2.0, side * d.pad_spacing_mm, 0.0));
    return r;
  }
};

// The one registration line.
const bool registered = (register_gripper_type(std::make_unique<DualPad>()), true);

nlohmann::json dual_pad_json() {
  return {{"name", "two_pads"}, {"type", "dual_pad"}, {"pad_diameter_mm", 8.0}, {"pad_spacing_mm", 30.0}};
}

TEST(TestOnlyGripperType, Is_registered_and_read_from_json_with_its_own_keys) {
  ASSERT_TRUE(registered);
  const std::vector<std::string> names = gripper_type_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "dual_pad"), names.end());
  const GripperDescription g = gripper_from_json(dual_pad_json(), "dual.json");
  EXPECT_EQ(g.type, "dual_pad");
  EXPECT_EQ(g.target, TargetFunction::vacuum);
  EXPECT_DOUBLE_EQ(g.parameters_as<DualPadDimensions>().pad_spacing_mm, 30.0);
  // Its record round-trips.
  EXPECT_EQ(to_json(gripper_from_json(to_json(g), "again")), to_json(g));
  EXPECT_EQ(to_json(g).at("pad_spacing_mm"), 30.0);
  // Its own checks and the shared ones, naming the key.
  auto error_of = [](const nlohmann::json& j) {
    return fge::test_support::error_of([&] { gripper_from_json(j, "dual.json"); });
  };
  nlohmann::json j = dual_pad_json();
  j.erase("pad_spacing_mm");
  EXPECT_NE(error_of(j).find("pad_spacing_mm"), std::string::npos) << error_of(j);
  j = dual_pad_json();
  j["pad_spacing_mm"] = 5.0;
  EXPECT_NE(error_of(j).find("dual.json: pad_spacing_mm: the pads overlap"), std::string::npos) << error_of(j);
  j = dual_pad_json();
  j["opening_mm"] = 5.0;  // a key of another type
  EXPECT_NE(error_of(j).find("dual.json: opening_mm: unknown key"), std::string::npos) << error_of(j);
  j = dual_pad_json();
  j["contact_min_count"] = 2;  // the multi-finger rule on a vacuum target
  EXPECT_NE(error_of(j).find("contact_min_count"), std::string::npos) << error_of(j);
  j = dual_pad_json();
  j["target"] = "multi_finger";
  EXPECT_NE(error_of(j).find("dual.json: target"), std::string::npos) << error_of(j);
}

TEST(TestOnlyGripperType, Gets_masks_outlines_and_a_period_from_its_shapes) {
  const GripperDescription g = gripper_from_json(dual_pad_json(), "dual.json");
  const double pitch = 0.5;
  const GripperModel m = build_gripper_model(g, pitch, 4);  // 0, pi/4, pi/2, 3 pi/4
  EXPECT_DOUBLE_EQ(m.description.period_rad, std::numbers::pi);
  EXPECT_FALSE(m.has_collision());
  EXPECT_DOUBLE_EQ(m.contact_width_mm, 38.0);  // 30 + 2 x 4
  const double pad_area_px = std::numbers::pi * 16.0 / (pitch * pitch);
  const int c = m.contact[0].width() / 2;
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(m.contact_area[i], 2 * pad_area_px, 2 * (std::numbers::pi * 8.0 / pitch / 2 + 2)) << i;
    EXPECT_EQ(m.contact_threshold[i], m.contact_area[i]);  // vacuum: the full pads
    EXPECT_EQ(m.contact[i](c, c), 0) << "no pad at the anchor";
  }
  // theta = 0: the pads at +-15 mm = +-30 px along x; theta = pi/2: along y (up and down).
  EXPECT_EQ(m.contact[0](c + 30, c), 1);
  EXPECT_EQ(m.contact[0](c - 30, c), 1);
  EXPECT_EQ(m.contact[0](c, c + 30), 0);
  EXPECT_EQ(m.contact[2](c, c - 30), 1);
  EXPECT_EQ(m.contact[2](c, c + 30), 1);
  EXPECT_EQ(m.contact[2](c + 30, c), 0);
  const GripperOutline o = gripper_outline(m, 0.0);
  ASSERT_EQ(o.contact.size(), 2u);
  for (const auto& circle : o.contact) {
    const double cx = circle.front().x() > 0 ? 30.0 : -30.0;
    for (const Eigen::Vector2d& p : circle) EXPECT_NEAR(std::hypot(p.x() - cx, p.y()), 8.0, 1e-9);
  }
}

TEST(TestOnlyGripperType, Runs_through_the_whole_pipeline) {
  // A 60 x 20 mm bar at 30 degrees: only along its length do both 8 mm pads find a full face
  // 30 mm apart (30 degrees off, a pad would reach 11.5 mm from the axis of a 10 mm half-width),
  // so the grasp's closing axis (the line through the pads) follows the bar; the graspable set is
  // symmetric about the bar's middle, so the smoothed score peaks there. (The default sigma, 0.3
  // of the 46 mm contact width, is wider than the set: the peak is below 1, unlike at 2 px.)
  SyntheticScene s;
  s.camera = default_camera();
  const double phi = std::numbers::pi / 6;
  s.objects = {{SyntheticObject::Kind::box, 0, 0, 60, 20, 10, 0, phi}};
  PipelineConfig config;
  config.graspability.orientations = 6;  // 0, 30, ... 150 degrees
  config.height_map.reference_depth_mm = s.floor_depth_mm;
  const PipelineResult r = run_pipeline(render_depth(s), s.camera, gripper_from_json(dual_pad_json(), "dual.json"), config);
  ASSERT_EQ(r.grasps.size(), 1u);
  const Grasp& best = r.grasps.front();
  EXPECT_EQ(best.orientation, 1);  // 30 degrees
  EXPECT_GT(best.score, 0.0);
  EXPECT_NEAR(best.x, s.camera.cx, 1.0);
  EXPECT_NEAR(best.y, s.camera.cy, 1.0);
}

}  // namespace
}  // namespace fge::pipeline
