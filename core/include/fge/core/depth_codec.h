#pragma once
// How depth in millimetres is stored in integer images, shared by the sensor (which writes)
// and the pipeline (which reads), so both sides agree to the bit.
//
// 16 bit (BOP convention): depth_mm = value * depth_scale, value 0 = invalid.
// 8 bit (the paper's sensor, 256 levels over a working range [near, far] mm):
//   value 0 = invalid; 255 = near ... 1 = far, linearly (bright = close, as a height map looks):
//   depth_mm = near + (255 - value) * (far - near) / 254.

#include <cstdint>

namespace fge {

struct WorkingRange {
  double near_mm = 300.0;
  double far_mm = 400.0;
};

// Returns 0 (invalid) for non-finite, non-positive or out-of-range depth.
std::uint16_t encode_depth16(double depth_mm, double depth_scale);
double decode_depth16(std::uint16_t value, double depth_scale);  // 0 -> 0 (invalid)

std::uint8_t encode_depth8(double depth_mm, const WorkingRange& range);  // outside range -> 0
double decode_depth8(std::uint8_t value, const WorkingRange& range);     // 0 -> 0 (invalid)

}  // namespace fge
