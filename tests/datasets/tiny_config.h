#pragma once
// The small dataset configuration the dataset tests share: a few parts, a small bin and a small
// image keep every dataset test well under a second.

#include <cstdint>

#include "fge/datasets/config.h"

namespace fge::datasets::test_support {

inline DatasetConfig tiny_config(std::uint64_t seed = 11) {
  DatasetConfig config;
  config.seed = seed;
  config.pile.bin.inner_length_mm = 80;
  config.pile.bin.inner_width_mm = 60;
  config.pile.bin.wall_height_mm = 30;
  config.pile.parts = {PartSpec{.kind = "nut"}, PartSpec{.kind = "washer"}};
  config.pile.count = 4;
  config.pile.drop_height_mm = 5;
  config.pile.physics.max_steps = 500;
  config.sensor.camera = {.fx = 145, .fy = 145, .cx = 79.5, .cy = 59.5, .width = 160, .height = 120, .depth_scale = 0.1};
  return config;
}

}  // namespace fge::datasets::test_support
