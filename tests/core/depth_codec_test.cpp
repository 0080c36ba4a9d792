#include "fge/core/depth_codec.h"

#include <cmath>

#include <gtest/gtest.h>

namespace fge {

TEST(DepthCodec, Sixteen_bit_round_trips_to_the_scale) {
  EXPECT_EQ(encode_depth16(650.0, 0.1), 6500);
  EXPECT_DOUBLE_EQ(decode_depth16(6500, 0.1), 650.0);
  EXPECT_EQ(encode_depth16(0.0, 1.0), 0);
  EXPECT_EQ(encode_depth16(NAN, 1.0), 0);
  EXPECT_EQ(encode_depth16(-3.0, 1.0), 0);
  EXPECT_EQ(encode_depth16(70000.0, 1.0), 0);  // does not fit: invalid, not clipped
  EXPECT_EQ(decode_depth16(0, 0.1), 0.0);
}

TEST(DepthCodec, Eight_bit_spans_the_working_range_bright_near) {
  const WorkingRange r{300.0, 400.0};
  EXPECT_EQ(encode_depth8(300.0, r), 255);
  EXPECT_EQ(encode_depth8(400.0, r), 1);
  EXPECT_EQ(encode_depth8(299.9, r), 0);
  EXPECT_EQ(encode_depth8(400.1, r), 0);
  EXPECT_DOUBLE_EQ(decode_depth8(255, r), 300.0);
  EXPECT_DOUBLE_EQ(decode_depth8(1, r), 400.0);
  EXPECT_EQ(decode_depth8(0, r), 0.0);
  // One level is (far - near) / 254; a round trip is within half a level.
  for (double z = 300.0; z <= 400.0; z += 0.37)
    EXPECT_NEAR(decode_depth8(encode_depth8(z, r), r), z, 0.5 * 100.0 / 254.0 + 1e-9);
}

}  // namespace fge
