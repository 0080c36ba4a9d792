#include "window.h"

#include <algorithm>
#include <cstring>

namespace fge::kernels::detail {

StackReach stack_reach(std::span<const Mask> masks) {
  StackReach reach;
  for (const Mask& m : masks) {
    reach.half_width = std::max(reach.half_width, m.width() / 2);
    reach.half_height = std::max(reach.half_height, m.height() / 2);
  }
  return reach;
}

std::vector<RowRun> row_runs(const Mask& mask, StackReach reach) {
  // Mask column u of a mask anchored at cx reads window column x + (reach - cx) + u.
  const int column_offset = reach.half_width - mask.width() / 2;
  const int row_offset = reach.half_height - mask.height() / 2;
  std::vector<RowRun> runs;
  for (int v = 0; v < mask.height(); ++v) {
    const std::uint8_t* row = mask.row(v);
    int u = 0;
    while (u < mask.width()) {
      if (!row[u]) {
        ++u;
        continue;
      }
      const int first = u;
      while (u < mask.width() && row[u]) ++u;
      runs.push_back({v + row_offset, first + column_offset, u - first});
    }
  }
  return runs;
}

std::int64_t mask_area(const Mask& mask) {
  std::int64_t area = 0;
  for (std::uint8_t v : mask.pixels()) area += v;
  return area;
}

void copy_window(BinaryView image, Rect window, std::uint8_t border, std::uint8_t* dst,
                 std::ptrdiff_t dst_stride) {
  const Rect inside = intersect(window, Rect{0, 0, image.width, image.height});
  for (int wy = 0; wy < window.height; ++wy) {
    std::uint8_t* out = dst + wy * dst_stride;
    const int y = window.y + wy;
    if (inside.empty() || y < inside.y || y >= inside.bottom()) {
      std::memset(out, border, static_cast<std::size_t>(window.width));
      continue;
    }
    const int left = inside.x - window.x;  // border columns before the image starts
    const int right = window.right() - inside.right();
    std::memset(out, border, static_cast<std::size_t>(left));
    std::memcpy(out + left, image.row(y) + inside.x, static_cast<std::size_t>(inside.width));
    std::memset(out + left + inside.width, border, static_cast<std::size_t>(right));
  }
}

namespace {

// Eight bytes, each 0 or 1, to eight bits (byte i -> bit i): one multiply gathers them into the
// top byte without carries (the partial products never share a bit position).
inline std::uint64_t gather_bits8(const std::uint8_t* bytes) {
  std::uint64_t v;
  std::memcpy(&v, bytes, 8);
  v &= 0x0101010101010101ull;  // a pixel is set when its byte is 1
  return (v * 0x0102040810204080ull) >> 56;
}

}  // namespace

void pack_window(BinaryView image, Rect window, std::uint8_t border, std::uint64_t* dst,
                 std::ptrdiff_t words_per_row) {
  const Rect inside = intersect(window, Rect{0, 0, image.width, image.height});
  const std::uint64_t border_word = border ? ~0ull : 0ull;
  for (int wy = 0; wy < window.height; ++wy) {
    std::uint64_t* out = dst + wy * words_per_row;
    const int y = window.y + wy;
    const bool row_inside = !inside.empty() && y >= inside.y && y < inside.bottom();
    const int left = row_inside ? inside.x - window.x : window.width;
    const int image_end = row_inside ? left + inside.width : window.width;
    const std::uint8_t* src = row_inside ? image.row(y) + inside.x - left : nullptr;
    const int full_words = window.width / 64;
    for (int w = 0; w < (window.width + 63) / 64; ++w) {
      const int x0 = w * 64;
      const int x1 = std::min(x0 + 64, window.width);
      std::uint64_t word = 0;
      if (x1 <= left || x0 >= image_end) {
        word = border_word;
      } else if (x0 >= left && x1 <= image_end && w < full_words) {
        for (int b = 0; b < 8; ++b) word |= gather_bits8(src + x0 + 8 * b) << (8 * b);
      } else {
        for (int x = x0; x < x1; ++x) {
          const std::uint64_t bit = (x < left || x >= image_end) ? border : (src[x] & 1u);
          word |= bit << (x - x0);
        }
      }
      if (x1 - x0 < 64) word &= (1ull << (x1 - x0)) - 1;  // bits past the window stay 0
      out[w] = word;
    }
    for (std::ptrdiff_t w = (window.width + 63) / 64; w < words_per_row; ++w) out[w] = 0;
  }
}

int fft_friendly_size(int minimum) {
  for (int n = std::max(minimum, 1);; ++n) {
    int m = n;
    for (int p : {2, 3, 5, 7})
      while (m % p == 0) m /= p;
    if (m == 1) return n;
  }
}

}  // namespace fge::kernels::detail
