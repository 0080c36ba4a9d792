// Membrane hole filling: fills what can be filled, never touches a measured pixel.
#include <gtest/gtest.h>

#include <algorithm>

#include "fge/core/error.h"
#include "test_scenes.h"

namespace fge::sensor {
namespace {

TEST(HoleFilling, FillsShadowsAndKeepsValidPixelsUnchanged) {
  const Scene scene = testing::box_on_floor(40, 40, 50);
  SensorConfig config;  // noise on, 16-bit
  const Frame raw = render(scene, config, 11);
  config.fill_holes = true;
  const Frame filled = render(scene, config, 11);
  float lo = 1e9f, hi = -1e9f;
  int raw_invalid = 0;
  for (std::size_t i = 0; i < raw.depth_mm.pixels().size(); ++i) {
    if (raw.valid.pixels()[i]) {
      ASSERT_EQ(filled.depth_mm.pixels()[i], raw.depth_mm.pixels()[i]);  // bit for bit
      ASSERT_EQ(filled.filled.pixels()[i], 0);
      lo = std::min(lo, raw.depth_mm.pixels()[i]);
      hi = std::max(hi, raw.depth_mm.pixels()[i]);
    } else {
      ++raw_invalid;
    }
  }
  ASSERT_GT(raw_invalid, 100);
  for (std::size_t i = 0; i < raw.depth_mm.pixels().size(); ++i) {
    if (raw.valid.pixels()[i]) continue;
    ASSERT_EQ(filled.valid.pixels()[i], 1);
    ASSERT_EQ(filled.filled.pixels()[i], 1);
    // The maximum principle: a harmonic fill stays within its boundary values.
    ASSERT_GE(filled.depth_mm.pixels()[i], lo - 1e-3f);
    ASSERT_LE(filled.depth_mm.pixels()[i], hi + 1e-3f);
  }
}

TEST(HoleFilling, LinearRampIsReproducedExactly) {
  // Harmonic functions (a linear ramp) are filled exactly.
  Image<float> depth(20, 10);
  Image<std::uint8_t> valid(20, 10, 1), filled;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x) depth(x, y) = 300.0f + 2.0f * x + 0.5f * y;
  for (int y = 3; y < 7; ++y)
    for (int x = 5; x < 12; ++x) valid(x, y) = 0, depth(x, y) = 0;
  fill_depth_holes(depth, valid, filled);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x) {
      EXPECT_NEAR(depth(x, y), 300.0f + 2.0f * x + 0.5f * y, 1e-3);
      EXPECT_EQ(valid(x, y), 1);
    }
  EXPECT_EQ(filled(8, 5), 1);
  EXPECT_EQ(filled(0, 0), 0);
}

TEST(HoleFilling, LeavesLargeOrUnboundedHolesAlone) {
  Image<float> depth(10, 10, 300.0f);
  Image<std::uint8_t> valid(10, 10, 1), filled;
  for (int x = 0; x < 10; ++x) valid(x, 5) = 0;  // a 10-pixel hole
  valid(2, 2) = 0;                               // a 1-pixel hole
  fill_depth_holes(depth, valid, filled, 5);
  EXPECT_EQ(valid(2, 2), 1);
  EXPECT_EQ(valid(4, 5), 0);
  Image<std::uint8_t> none(4, 4, 0), f;
  Image<float> d(4, 4, 0.0f);
  fill_depth_holes(d, none, f);  // nothing valid: nothing to fill from
  EXPECT_EQ(none(1, 1), 0);
  Image<std::uint8_t> wrong(3, 3, 0);
  EXPECT_THROW(fill_depth_holes(d, wrong, f), Error);
}

}  // namespace
}  // namespace fge::sensor
