// compare_kernels (analysis/): every registered kernel is identical to naive on the built-in
// scene and on small synthetic scenes, for both shipped grippers; an injected broken kernel is
// caught at the exact candidate, orientation and pixel; bad input throws fge::Error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "fge/analysis/compare_kernels.h"
#include "fge/core/error.h"
#include "fge/kernels/registry.h"
#include "fge/pipeline/synthetic_scene.h"

namespace fge::analysis {
namespace {

using pipeline::GripperDescription;
using pipeline::PipelineConfig;
using pipeline::SyntheticObject;
using pipeline::SyntheticScene;
using Kind = SyntheticObject::Kind;

GripperDescription shipped(const std::string& name) {
  return pipeline::load_gripper(std::string(FGE_SOURCE_DIR) + "/grippers/" + name + ".json");
}

// Small frames keep naive (the reference) fast at N = 8.
SyntheticScene small_scene(int width, int height, std::vector<SyntheticObject> objects) {
  SyntheticScene s;
  s.camera = pipeline::default_camera();
  s.camera.width = width;
  s.camera.height = height;
  s.camera.cx = (width - 1) / 2.0;
  s.camera.cy = (height - 1) / 2.0;
  s.objects = std::move(objects);
  return s;
}

PipelineConfig config_n8() {
  PipelineConfig c;
  c.graspability.orientations = 8;
  return c;
}

std::string describe(const CompareReport& r) {
  std::string out;
  for (const KernelComparison& k : r.kernels)
    for (const Mismatch& m : k.mismatches) out += m.message + "\n";
  return out;
}

void expect_all_identical(const CompareReport& r) {
  EXPECT_TRUE(r.all_identical()) << describe(r);
  ASSERT_EQ(r.kernels.size(), kernels::kernel_names().size());
  EXPECT_EQ(r.kernels.front().kernel, "naive");
  EXPECT_GT(r.candidates, 0u);
  for (const KernelComparison& k : r.kernels) {
    EXPECT_TRUE(k.ran_pipeline) << k.kernel;
    EXPECT_TRUE(k.error.empty()) << k.kernel << ": " << k.error;
    EXPECT_EQ(k.total_ms.size(), static_cast<std::size_t>(r.repetitions)) << k.kernel;
    ASSERT_TRUE(k.x_naive.has_value()) << k.kernel;
    EXPECT_EQ(k.grasps, r.grasps) << k.kernel;
    if (k.reference) continue;
    EXPECT_GT(k.decision_maps, 0) << k.kernel << ": level 1 must have compared decision maps";
    if (k.computes_counts) EXPECT_EQ(k.count_maps, k.decision_maps) << k.kernel;
    else EXPECT_EQ(k.count_maps, 0) << k.kernel;
  }
}

struct SceneCase {
  const char* name;
  SyntheticScene scene;
  bool holes;  // punch pixels without measurement (invalid = collision)
};

std::vector<SceneCase> small_scenes() {
  return {
      {"touching_boxes_and_pin",
       small_scene(200, 160, {{Kind::box, -14, -6, 30, 12, 10, 0, 0.3}, {Kind::box, 6, 2, 20, 12, 6, 0, 1.2},
                              {Kind::cylinder, 4, 26, 30, 10, 0, 0, -0.4}}),
       false},
      {"wedge_and_tilted_block",
       small_scene(180, 150, {{Kind::wedge, -12, 0, 30, 18, 4, 12, 0.5}, {Kind::box, 18, -10, 14, 14, 15, 0, 0.785}}),
       false},
      // Parts cut by the image border: masks reach outside, so the border rule matters.
      {"parts_at_the_border",
       small_scene(160, 130, {{Kind::box, -40, 0, 30, 14, 9, 0, 0.1}, {Kind::box, 25, -32, 20, 20, 7, 0, 0.6}}),
       false},
      {"shadow_holes",
       small_scene(200, 160, {{Kind::box, 0, 0, 26, 14, 11, 0, 0.2}, {Kind::box, -30, 20, 16, 16, 5, 0, 0}}), true},
  };
}

Image<float> depth_of(const SceneCase& c) {
  Image<float> depth = pipeline::render_depth(c.scene);
  if (c.holes)  // a projector shadow beside the box and a few scattered dropouts
    for (int y = 0; y < depth.height(); ++y)
      for (int x = 0; x < depth.width(); ++x)
        if ((x >= 120 && x < 128 && y >= 60 && y < 100) || (x * 7 + y * 13) % 97 == 0) depth(x, y) = 0.0f;
  return depth;
}

class CompareKernelsScenes : public ::testing::TestWithParam<std::tuple<int, std::string>> {};

TEST_P(CompareKernelsScenes, Every_kernel_is_identical_to_naive) {
  const auto [index, gripper_name] = GetParam();
  const SceneCase c = small_scenes()[index];
  CompareOptions options;
  options.repetitions = 2;  // the second run also checks that each kernel repeats itself
  const CompareReport r = compare_kernels(depth_of(c), c.scene.camera, shipped(gripper_name), config_n8(),
                                          std::vector<std::string>{}, options);
  SCOPED_TRACE(c.name);
  expect_all_identical(r);
}

INSTANTIATE_TEST_SUITE_P(Scenes, CompareKernelsScenes,
                         ::testing::Combine(::testing::Values(0, 1, 2, 3), ::testing::Values("two_finger", "vacuum")),
                         [](const auto& info) {
                           return std::string(small_scenes()[std::get<0>(info.param)].name) + "_" +
                                  std::get<1>(info.param);
                         });

TEST(CompareKernelsBuiltin, Every_kernel_is_identical_to_naive_for_both_grippers) {
  const SyntheticScene s = pipeline::builtin_scene();
  const Image<float> depth = pipeline::render_depth(s);
  CompareOptions options;
  options.repetitions = 1;
  for (const char* name : {"two_finger", "vacuum"}) {
    SCOPED_TRACE(name);
    const CompareReport r = compare_kernels(depth, s.camera, shipped(name), config_n8(), std::vector<std::string>{}, options);
    expect_all_identical(r);
    EXPECT_EQ(r.image_size, (Size{640, 480}));
    EXPECT_EQ(r.orientations, 8);
    EXPECT_GE(r.grasps, 3u);
    const nlohmann::json j = to_json(r);
    EXPECT_TRUE(j.at("all_identical").get<bool>());
    EXPECT_TRUE(j.at("first_mismatch").is_null());
    EXPECT_EQ(j.at("kernels").size(), r.kernels.size());
  }
}

// naive with one count changed at one image pixel of one orientation, wherever a ROI covers it.
class BrokenKernel : public kernels::Kernel {
 public:
  BrokenKernel(int x, int y, int orientation, bool counts) : x_(x), y_(y), orientation_(orientation), counts_(counts) {}
  std::string_view name() const override { return counts_ ? "broken_count" : "broken_decision"; }
  std::string_view description() const override { return "naive with one value flipped (test)"; }
  bool computes_counts() const override { return counts_; }
  std::unique_ptr<kernels::PreparedKernel> prepare(std::span<const kernels::Mask> masks, Size size,
                                                   const kernels::KernelOptions& options) const override {
    return std::make_unique<Prepared>(*this, kernels::find_kernel("naive").prepare(masks, size, options));
  }

 private:
  struct Prepared : kernels::PreparedKernel {
    Prepared(const BrokenKernel& k, std::unique_ptr<kernels::PreparedKernel> naive) : k(k), naive(std::move(naive)) {}
    void count(kernels::BinaryView image, Rect roi, std::uint8_t border, std::span<Image<std::int32_t>> counts) override {
      if (!k.counts_) throw Error("kernel broken_decision", "computes decisions only");
      naive->count(image, roi, border, counts);
      if (roi.contains(k.x_, k.y_)) {
        std::int32_t& v = counts[k.orientation_](k.x_ - roi.x, k.y_ - roi.y);
        v = v == 0 ? 1 : v - 1;  // off by one, towards "contact" when there was none
      }
    }
    void decide(kernels::BinaryView image, Rect roi, std::uint8_t border, std::span<const std::int32_t> thresholds,
                std::span<Image<std::uint8_t>> decisions) override {
      if (k.counts_) return kernels::PreparedKernel::decide(image, roi, border, thresholds, decisions);
      naive->decide(image, roi, border, thresholds, decisions);
      if (roi.contains(k.x_, k.y_)) {
        std::uint8_t& v = decisions[k.orientation_](k.x_ - roi.x, k.y_ - roi.y);
        v = v ? 0 : 1;
      }
    }
    const BrokenKernel& k;
    std::unique_ptr<kernels::PreparedKernel> naive;
  };
  int x_, y_, orientation_;
  bool counts_;
};

struct BrokenSetup {
  SceneCase scene = small_scenes()[0];
  Image<float> depth = depth_of(scene);
  GripperDescription gripper = shipped("two_finger");
  pipeline::PipelineResult reference;
  int x = 0, y = 0, first_candidate = -1;

  BrokenSetup() {
    PipelineConfig c = config_n8();
    reference = pipeline::run_pipeline(depth, scene.scene.camera, gripper, c);
    // A pixel inside the second candidate's ROI: the first candidate whose ROI holds it is where
    // the mismatch must be reported (candidates are checked in order).
    const Rect roi = reference.candidates.at(1).roi;
    x = roi.x + roi.width / 2 + 3;
    y = roi.y + roi.height / 3;
    for (const auto& cand : reference.candidates)
      if (cand.roi.contains(x, y)) {
        first_candidate = cand.candidate;
        break;
      }
  }
};

TEST(CompareKernelsBroken, A_flipped_count_is_reported_at_its_candidate_orientation_and_pixel) {
  BrokenSetup s;
  ASSERT_GE(s.first_candidate, 0);
  const BrokenKernel broken(s.x, s.y, 5, true);
  std::vector<const kernels::Kernel*> list{&kernels::find_kernel("fast"), &broken};
  CompareOptions options;
  options.repetitions = 1;
  const CompareReport r = compare_kernels(s.depth, s.scene.scene.camera, s.gripper, config_n8(), list, options);
  ASSERT_EQ(r.kernels.size(), 3u);
  EXPECT_EQ(r.kernels[0].kernel, "naive");
  EXPECT_TRUE(r.kernels[1].identical) << describe(r);
  const KernelComparison& k = r.kernels[2];
  EXPECT_FALSE(k.identical);
  EXPECT_FALSE(k.ran_pipeline);  // not in the registry: level 1 only
  EXPECT_FALSE(k.median_ms.has_value());
  EXPECT_FALSE(r.all_identical());
  ASSERT_NE(k.first_mismatch(), nullptr);
  const Mismatch& m = *k.first_mismatch();
  EXPECT_EQ(r.first_mismatch(), &m);
  EXPECT_EQ(m.stage, "contact counts");
  EXPECT_EQ(m.candidate, s.first_candidate);
  EXPECT_EQ(m.orientation, 5);
  EXPECT_EQ(m.x, s.x);
  EXPECT_EQ(m.y, s.y);
  EXPECT_EQ(m.differing, 1);
  const int naive_value = std::stoi(m.reference), value = std::stoi(m.value);
  EXPECT_EQ(value, naive_value == 0 ? 1 : naive_value - 1);
  EXPECT_NE(m.message.find("broken_count"), std::string::npos) << m.message;
  EXPECT_NE(m.message.find("orientation 5"), std::string::npos) << m.message;
  EXPECT_NE(m.message.find("(x " + std::to_string(s.x) + ", y " + std::to_string(s.y) + ")"), std::string::npos)
      << m.message;
  const nlohmann::json j = to_json(r);
  EXPECT_FALSE(j.at("all_identical").get<bool>());
  EXPECT_EQ(j.at("first_mismatch").at("pixel"), nlohmann::json::array({s.x, s.y}));
  EXPECT_EQ(j.at("kernels").at(2).at("first_mismatch").at("stage"), "contact counts");
}

TEST(CompareKernelsBroken, A_flipped_decision_of_a_decision_only_kernel_is_reported) {
  BrokenSetup s;
  ASSERT_GE(s.first_candidate, 0);
  const BrokenKernel broken(s.x, s.y, 2, false);
  CompareOptions options;
  options.repetitions = 1;
  const CompareReport r = compare_kernels(s.depth, s.scene.scene.camera, s.gripper, config_n8(),
                                          std::vector<const kernels::Kernel*>{&broken}, options);
  ASSERT_EQ(r.kernels.size(), 2u);
  const KernelComparison& k = r.kernels[1];
  EXPECT_EQ(k.count_maps, 0);  // count() would throw: never called for a decision-only kernel
  ASSERT_NE(k.first_mismatch(), nullptr);
  const Mismatch& m = *k.first_mismatch();
  EXPECT_EQ(m.stage, "contact decisions");
  EXPECT_EQ(m.candidate, s.first_candidate);
  EXPECT_EQ(m.orientation, 2);
  EXPECT_EQ(m.x, s.x);
  EXPECT_EQ(m.y, s.y);
  EXPECT_NE(m.value, m.reference);
  EXPECT_TRUE(k.error.empty()) << k.error;
}

TEST(CompareResults, One_ulp_and_the_sign_of_zero_count_as_differences) {
  const SceneCase c = small_scenes()[0];
  const pipeline::PipelineResult ref =
      pipeline::run_pipeline(depth_of(c), c.scene.camera, shipped("two_finger"), config_n8());
  ASSERT_GE(ref.grasps.size(), 2u);
  EXPECT_FALSE(compare_results(ref, ref, "same").has_value());

  pipeline::PipelineResult ulp = ref;
  ulp.grasps[1].pose.world_mm.z() = std::nextafter(ulp.grasps[1].pose.world_mm.z(), 1e9);
  const auto m = compare_results(ulp, ref, "ulp");
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->stage, "grasps");
  EXPECT_EQ(m->rank, 2);
  EXPECT_EQ(m->field, "pose.world_mm.z");
  EXPECT_NE(m->value, m->reference);  // printed alike at 17 digits at worst: then with their bits
  EXPECT_NE(m->message.find("rank 2"), std::string::npos) << m->message;

  pipeline::PipelineResult zero = ref;
  zero.candidates[0].theta = zero.candidates[0].theta == 0.0 ? -0.0 : 0.0;
  const auto z = compare_results(zero, ref, "zero");
  ASSERT_TRUE(z.has_value());
  EXPECT_EQ(z->stage, "candidates");  // candidates are compared before grasps
  EXPECT_EQ(z->field, "theta");

  pipeline::PipelineResult map = ref;
  const auto k = std::find_if(map.candidates.begin(), map.candidates.end(), [](const auto& cg) { return cg.found; });
  ASSERT_NE(k, map.candidates.end());
  k->graspable(3, 4) ^= 1;
  const auto g = compare_results(map, ref, "map");
  ASSERT_TRUE(g.has_value());
  EXPECT_EQ(g->field, "graspable");
  EXPECT_EQ(g->x, k->roi.x + 3);
  EXPECT_EQ(g->y, k->roi.y + 4);

  pipeline::PipelineResult fewer = ref;
  fewer.grasps.pop_back();
  const auto f = compare_results(fewer, ref, "fewer");
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->field, "count");
}

TEST(CompareKernelsBadInput, Throws_fge_error) {
  const SceneCase c = small_scenes()[1];
  const Image<float> depth = depth_of(c);
  const GripperDescription g = shipped("vacuum");
  EXPECT_THROW(compare_kernels(depth, c.scene.camera, g, config_n8(), std::vector<std::string>{"no_such_kernel"}), Error);
  EXPECT_THROW(compare_kernels(depth, c.scene.camera, g, config_n8(), std::vector<std::string>{"fft", "fft"}), Error);
  CompareOptions zero;
  zero.repetitions = 0;
  EXPECT_THROW(compare_kernels(depth, c.scene.camera, g, config_n8(), std::vector<std::string>{}, zero), Error);
  EXPECT_THROW(compare_kernels(Image<float>{}, c.scene.camera, g, config_n8(), std::vector<std::string>{"fft"}), Error);
  PipelineConfig bad = config_n8();
  bad.graspability.orientations = 0;
  EXPECT_THROW(compare_kernels(depth, c.scene.camera, g, bad, std::vector<std::string>{"fft"}), Error);
  EXPECT_THROW(compare_kernels(depth, c.scene.camera, g, config_n8(), std::vector<const kernels::Kernel*>{nullptr}), Error);
}

TEST(CompareKernelsNames, Naive_is_added_first_and_the_order_kept) {
  const SceneCase c = small_scenes()[2];
  CompareOptions options;
  options.repetitions = 3;
  options.check_raw_outputs = false;
  const CompareReport r = compare_kernels(depth_of(c), c.scene.camera, shipped("vacuum"), config_n8(),
                                          std::vector<std::string>{"bitand", "fft"}, options);
  ASSERT_EQ(r.kernels.size(), 3u);
  EXPECT_EQ(r.kernels[0].kernel, "naive");
  EXPECT_EQ(r.kernels[1].kernel, "bitand");
  EXPECT_EQ(r.kernels[2].kernel, "fft");
  EXPECT_TRUE(r.all_identical()) << describe(r);
  EXPECT_EQ(r.kernels[1].decision_maps, 0);  // level 1 switched off
  EXPECT_EQ(r.kernels[2].total_ms.size(), 3u);
  EXPECT_DOUBLE_EQ(*r.kernels[0].x_naive, 1.0);
}

}  // namespace
}  // namespace fge::analysis
