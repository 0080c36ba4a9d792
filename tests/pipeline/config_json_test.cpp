// The depth, height_map and segmentation sections read through the strict reader (core/json.h):
// wrong types, fractional counts and unknown keys are errors naming the file and the key.
#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/pipeline/pipeline.h"
#include "support/error_of.h"

namespace fge::pipeline {
namespace {

// The message of the error from_json throws on `text`, or "" when it does not throw.
std::string error_of(const std::string& text) {
  PipelineConfig c;
  return fge::test_support::error_of([&] { from_json(nlohmann::json::parse(text), c, "cfg.json"); });
}

TEST(ConfigJson, Front_end_sections_are_strict_and_name_the_key) {
  EXPECT_EQ(error_of(R"({"segmentation": {"min_area_px": 8.5}})"),
            "cfg.json: segmentation.min_area_px: must be a whole number");
  EXPECT_EQ(error_of(R"({"segmentation": {"edge_threshold_mm": "big"}})").rfind("cfg.json: segmentation.edge_threshold_mm", 0), 0u);
  EXPECT_EQ(error_of(R"({"segmentation": {"workspace": [1, 2, 3]}})"), "cfg.json: segmentation.workspace: must be \"auto\", \"full\" or [x, y, w, h]");
  EXPECT_EQ(error_of(R"({"segmentation": {"workspace": [1, 2, 3, 4.5]}})"),
            "cfg.json: segmentation.workspace[3]: must be a whole number");
  EXPECT_EQ(error_of(R"({"height_map": {"reference_depth_mm": true}})"),
            "cfg.json: height_map.reference_depth_mm: must be a number");
  EXPECT_EQ(error_of(R"({"height_map": {"background": 3}})"), "cfg.json: height_map.background: must be a string");
  EXPECT_EQ(error_of(R"({"depth": {"float_unit": 1}})"), "cfg.json: depth.float_unit: must be a string");
  EXPECT_NE(error_of(R"({"depth": {"scale": 1}})").find("cfg.json: depth.scale: unknown key"), std::string::npos);
  EXPECT_EQ(error_of(R"({"segmentation": {"comment": "ignored", "min_area_px": 80}})"), "");
  PipelineConfig c;
  from_json(nlohmann::json::parse(R"({"segmentation": {"workspace": [1, 2, 30, 40]}, "depth": {"range8_far_mm": 500}})"),
            c, "cfg.json");
  EXPECT_EQ(c.segmentation.workspace, (Rect{1, 2, 30, 40}));
  EXPECT_EQ(c.depth.range8.far_mm, 500.0);
}

}  // namespace
}  // namespace fge::pipeline
