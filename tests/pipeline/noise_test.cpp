// The noise estimator on synthetic depth with a known noise: Gaussian, depth-dependent, quantised,
// on a scene with edges (which must not bias it much), and too few measurements (a message).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fge/core/error.h"
#include "fge/pipeline/height_map.h"
#include "fge/pipeline/noise.h"
#include "fge/pipeline/segmentation.h"
#include "fge/pipeline/synthetic_scene.h"

namespace fge::pipeline {
namespace {

// The built-in scene (boxes, cylinders on a floor at 350 mm) with noise sigma(z) = k z^2, optional
// quantisation to `step` mm.
Image<float> noisy_builtin(double sigma_at_350, double step, std::uint32_t seed) {
  const SyntheticScene s = builtin_scene();
  Image<float> depth = render_depth(s);
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (float& z : depth.pixels()) {
    const double sigma = sigma_at_350 * (z / 350.0) * (z / 350.0);
    double v = z + sigma * gauss(rng);
    if (step > 0) v = std::round(v / step) * step;
    z = static_cast<float>(v);
  }
  return depth;
}

TEST(Noise, Chi_square_median_is_accurate) {
  // Exact medians of chi-square with 5, 13 and 61 degrees of freedom.
  EXPECT_NEAR(chi_square_median(5), 4.35146, 4.35146 * 3e-3);
  EXPECT_NEAR(chi_square_median(13), 12.33981, 12.33981 * 1e-3);
  EXPECT_NEAR(chi_square_median(61), 60.33466, 60.33466 * 1e-3);
}

TEST(Noise, Recovers_a_known_gaussian_noise_at_several_levels) {
  const CameraIntrinsics camera = builtin_scene().camera;
  for (const double sigma : {0.1, 0.34, 0.7, 1.4}) {
    const NoiseEstimate e = estimate_noise(noisy_builtin(sigma, 0.0, 3), camera, {});
    ASSERT_TRUE(e.valid) << e.message;
    // The floor (350 mm) dominates; the boxes' tops lie 10-30 mm above it.
    EXPECT_NEAR(e.sigma_at(350.0), sigma, 0.1 * sigma) << "configured " << sigma;
    EXPECT_EQ(e.quantisation_step_mm, 0.0);  // float values: no grid
    EXPECT_GT(e.patches_used, 1000);
  }
}

TEST(Noise, Finds_the_quantisation_step_and_never_reports_less_than_its_scatter) {
  const CameraIntrinsics camera = builtin_scene().camera;
  const NoiseEstimate e = estimate_noise(noisy_builtin(0.34, 0.1, 4), camera, {});
  ASSERT_TRUE(e.valid);
  EXPECT_NEAR(e.quantisation_step_mm, 0.1, 1e-4);
  EXPECT_NEAR(e.sigma_at(350.0), std::sqrt(0.34 * 0.34 + 0.01 / 12), 0.034);
  // Coarse steps on a noise-free frame: what remains is the quantisation's own scatter.
  const NoiseEstimate coarse = estimate_noise(noisy_builtin(0.0, 0.4, 5), camera, {});
  ASSERT_TRUE(coarse.valid);
  EXPECT_NEAR(coarse.quantisation_step_mm, 0.4, 1e-4);
  EXPECT_GE(coarse.sigma_at(350.0), 0.4 / std::sqrt(12.0) - 1e-9);
}

TEST(Noise, Too_few_measurements_give_a_message_not_an_estimate) {
  const CameraIntrinsics camera = builtin_scene().camera;
  Image<float> depth = noisy_builtin(0.34, 0.0, 6);
  // Keep only a 40 x 40 pixel window: 25 patches at the default stride.
  for (int y = 0; y < depth.height(); ++y)
    for (int x = 0; x < depth.width(); ++x)
      if (x >= 40 || y >= 40) depth(x, y) = 0.0f;
  const NoiseEstimate e = estimate_noise(depth, camera, {});
  EXPECT_FALSE(e.valid);
  EXPECT_NE(e.message.find("patches facing the sensor"), std::string::npos) << e.message;
  EXPECT_EQ(e.sigma_at(350.0), 0.0);
  NoiseConfig bad;
  bad.patch_px = 2;
  EXPECT_THROW(estimate_noise(depth, camera, bad), Error);
}

}  // namespace
}  // namespace fge::pipeline

namespace fge::pipeline {
namespace {

TEST(NoiseDefaults, Reduce_to_the_fixed_defaults_without_noise_and_grow_with_it) {
  EXPECT_DOUBLE_EQ(auto_edge_threshold_mm(0, 0), 2.0);
  EXPECT_DOUBLE_EQ(auto_plane_rms_tolerance_mm(0), 0.5);
  EXPECT_DOUBLE_EQ(auto_vacuum_flatness_mm(0), 0.5);
  EXPECT_NEAR(auto_edge_threshold_mm(1.0, 0.1), 2 * std::sqrt(2.0), 1e-12);
  EXPECT_DOUBLE_EQ(auto_edge_threshold_mm(0.5, 0.1), 2.0);  // 2 sqrt(2) 0.5 mm is below the 2 mm floor
  EXPECT_DOUBLE_EQ(auto_edge_threshold_mm(0.1, 1.0), 3.0);  // coarse steps: 3 steps
  EXPECT_NEAR(auto_plane_rms_tolerance_mm(1.0), std::hypot(0.5, 2.0), 1e-12);
  EXPECT_GT(auto_vacuum_flatness_mm(2.0), 4.0);
}

TEST(NoiseDefaults, Auto_values_read_and_parse_strictly) {
  EXPECT_FALSE(parse_auto("auto", "--tau").has_value());
  EXPECT_DOUBLE_EQ(*parse_auto("4.5", "--tau"), 4.5);
  EXPECT_THROW(parse_auto("4.5mm", "--tau"), Error);
  EXPECT_THROW(parse_auto("", "--tau"), Error);
  EXPECT_THROW(parse_auto("nan", "--tau"), Error);
  const nlohmann::json j = {{"a", "auto"}, {"b", 3}, {"c", "big"}};
  json::ObjectReader r(j, "cfg.json", "segmentation");
  AutoMm a = 1.0, b, c;
  read_auto(r, "a", a);
  read_auto(r, "b", b);
  EXPECT_FALSE(a.has_value());
  EXPECT_DOUBLE_EQ(b.value(), 3.0);
  try {
    read_auto(r, "c", c);
    FAIL() << "a string other than auto was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("segmentation.c"), std::string::npos) << e.what();
  }
  EXPECT_EQ(auto_to_json(std::nullopt), "auto");
  EXPECT_EQ(auto_to_json(2.5), 2.5);
}

TEST(NoiseDefaults, Segmentation_derives_tau_from_the_noise_unless_fixed) {
  const SyntheticScene s = builtin_scene();
  const Image<float> depth = noisy_builtin(0.7, 0.0, 8);
  const NoiseEstimate e = estimate_noise(depth, s.camera, {});
  ASSERT_TRUE(e.valid);
  const HeightMap map = make_height_map(depth, {});
  SegmentationConfig c;
  const Segmentation derived = segment(map, c, {}, 0.58, &e, 350.0);
  EXPECT_NEAR(derived.noise_sigma_mm, 0.7, 0.07);
  EXPECT_DOUBLE_EQ(derived.edge_threshold_mm, auto_edge_threshold_mm(derived.noise_sigma_mm, 0));
  EXPECT_DOUBLE_EQ(derived.plane_rms_tolerance_mm, auto_plane_rms_tolerance_mm(derived.noise_sigma_mm));
  ASSERT_FALSE(derived.candidates.empty());
  EXPECT_GT(derived.candidates[0].noise_sigma_mm, 0.5);
  const Segmentation none = segment(map, c, {}, 0.58);  // no estimate: the noise-free values
  EXPECT_DOUBLE_EQ(none.edge_threshold_mm, 2.0);
  c.edge_threshold_mm = 3.0;
  c.plane_rms_tolerance_mm = 0.25;
  const Segmentation fixed = segment(map, c, {}, 0.58, &e, 350.0);
  EXPECT_DOUBLE_EQ(fixed.edge_threshold_mm, 3.0);
  EXPECT_DOUBLE_EQ(fixed.plane_rms_tolerance_mm, 0.25);
}

}  // namespace
}  // namespace fge::pipeline
