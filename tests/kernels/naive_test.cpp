// The reference kernel against hand-computed counts: if naive is wrong, everything is.
#include <gtest/gtest.h>

#include "fge/core/error.h"
#include "fge/kernels/registry.h"

namespace fge::kernels {
namespace {

Mask make_mask(int w, int h, std::initializer_list<int> bits) {
  Mask m(w, h);
  int k = 0;
  for (int b : bits) m.pixels()[k++] = static_cast<std::uint8_t>(b);
  return m;
}

TEST(NaiveKernel, Counts_a_cross_over_a_small_image_with_border) {
  // 4x3 image, all ones; cross-shaped 3x3 mask (5 pixels).
  Image<std::uint8_t> image(4, 3, 1);
  const Mask cross = make_mask(3, 3, {0, 1, 0, 1, 1, 1, 0, 1, 0});
  auto prepared = find_kernel("naive").prepare(std::span(&cross, 1), image.size());
  std::vector<Image<std::int32_t>> out(1);
  prepared->count(image.view(), {0, 0, 4, 3}, 0, out);
  // Corner (0,0): centre, right, down inside -> 3. Edge (1,0): left, centre, right, down -> 4.
  EXPECT_EQ(out[0](0, 0), 3);
  EXPECT_EQ(out[0](1, 0), 4);
  EXPECT_EQ(out[0](1, 1), 5);
  EXPECT_EQ(out[0](3, 2), 3);
  prepared->count(image.view(), {0, 0, 4, 3}, 1, out);
  EXPECT_EQ(out[0](0, 0), 5);  // border pixels count as 1
}

TEST(NaiveKernel, Is_correlation_with_the_anchor_at_the_centre) {
  // A single set image pixel at (2, 2); a mask with one set pixel right of centre (u = cx + 1).
  Image<std::uint8_t> image(5, 5, 0);
  image(2, 2) = 1;
  const Mask right = make_mask(3, 1, {0, 0, 1});
  auto prepared = find_kernel("naive").prepare(std::span(&right, 1), image.size());
  std::vector<Image<std::int32_t>> out(1);
  prepared->count(image.view(), {0, 0, 5, 5}, 0, out);
  // count(x, y) reads image(x + 1, y): only position (1, 2) sees the pixel.
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 5; ++x) EXPECT_EQ(out[0](x, y), (x == 1 && y == 2) ? 1 : 0) << x << "," << y;
}

TEST(NaiveKernel, Roi_output_is_relative_to_the_roi) {
  Image<std::uint8_t> image(6, 6, 0);
  image(4, 5) = 1;
  const Mask dot = make_mask(1, 1, {1});
  auto prepared = find_kernel("naive").prepare(std::span(&dot, 1), image.size());
  std::vector<Image<std::int32_t>> out(1);
  prepared->count(image.view(), {3, 4, 3, 2}, 0, out);
  ASSERT_EQ(out[0].width(), 3);
  ASSERT_EQ(out[0].height(), 2);
  EXPECT_EQ(out[0](1, 1), 1);
  std::vector<Image<std::uint8_t>> decisions(1);
  const std::int32_t threshold = 1;
  prepared->decide(image.view(), {3, 4, 3, 2}, 0, std::span(&threshold, 1), decisions);
  EXPECT_EQ(decisions[0](1, 1), 1);
  EXPECT_EQ(decisions[0](0, 0), 0);
}

TEST(NaiveKernel, Rejects_bad_arguments) {
  const Kernel& k = find_kernel("naive");
  const Mask even(2, 3, 1);
  EXPECT_THROW(k.prepare(std::span(&even, 1), {4, 4}), Error);
  EXPECT_THROW(k.prepare(std::span<const Mask>{}, {4, 4}), Error);
  Mask bad(3, 3, 0);
  bad(1, 1) = 7;
  EXPECT_THROW(k.prepare(std::span(&bad, 1), {4, 4}), Error);
  const Mask ok(3, 3, 1);
  auto prepared = k.prepare(std::span(&ok, 1), {4, 4});
  Image<std::uint8_t> image(4, 4, 0);
  std::vector<Image<std::int32_t>> out(1);
  EXPECT_THROW(prepared->count(image.view(), {2, 2, 3, 3}, 0, out), Error);  // ROI leaves image
  EXPECT_THROW(prepared->count(image.view(), {0, 0, 0, 3}, 0, out), Error);  // empty ROI
  EXPECT_THROW(prepared->count(image.view(), {0, 0, 4, 4}, 2, out), Error);  // border not 0/1
  Image<std::uint8_t> other(5, 4, 0);
  EXPECT_THROW(prepared->count(other.view(), {0, 0, 4, 4}, 0, out), Error);  // wrong size
  EXPECT_THROW(find_kernel("no-such-kernel"), Error);
}

}  // namespace
}  // namespace fge::kernels
