#pragma once
// Private helpers every fast kernel shares: the readable window, the border rule, packed rows and
// a mask's decomposition into row runs (ALGORITHM.md section 4).
//
// The readable window of a call is the ROI grown by the largest half-width and half-height of the
// mask stack. Kernels copy (or pack) exactly that window, with pixels outside the image replaced
// by the border value, and never read the image elsewhere: pixels beyond it may be stale.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "fge/kernels/kernel.h"

namespace fge::kernels::detail {

// The largest half-size over a stack of masks: how far the window reaches beyond the ROI.
struct StackReach {
  int half_width = 0;
  int half_height = 0;
};
StackReach stack_reach(std::span<const Mask> masks);

// The ROI grown by the reach; may extend beyond the image (those pixels read as the border).
inline Rect readable_window(Rect roi, StackReach reach) {
  return {roi.x - reach.half_width, roi.y - reach.half_height, roi.width + 2 * reach.half_width,
          roi.height + 2 * reach.half_height};
}

// One horizontal run of set mask pixels, in window coordinates relative to the output pixel:
// output (x, y) of the ROI reads window pixels (x + start .. x + start + length - 1, y + row).
struct RowRun {
  int row = 0;
  int start = 0;
  int length = 0;
};
// Row runs of one mask anchored at its centre, for a window grown by `reach`.
std::vector<RowRun> row_runs(const Mask& mask, StackReach reach);

// Number of set pixels: the largest count the mask can produce.
std::int64_t mask_area(const Mask& mask);

// Copies the window into dst (window.width bytes a row, dst_stride apart), pixels outside the
// image set to `border`. Reads only image pixels inside the window.
void copy_window(BinaryView image, Rect window, std::uint8_t border, std::uint8_t* dst,
                 std::ptrdiff_t dst_stride);

// Packs the window one bit a pixel, least significant bit first: pixel x of window row y is bit
// x % 64 of word y * words_per_row + x / 64. Bits past window.width in each row are 0.
// words_per_row must be at least (window.width + 63) / 64.
void pack_window(BinaryView image, Rect window, std::uint8_t border, std::uint64_t* dst,
                 std::ptrdiff_t words_per_row);

// Smallest n >= minimum whose prime factors are all 2, 3, 5 or 7 (sizes FFT libraries like).
int fft_friendly_size(int minimum);

}  // namespace fge::kernels::detail
