#pragma once
// Connected regions of a binary image as runs (pipeline-internal): a row's maximal spans of set
// bytes, joined across rows by union-find. The one way the pipeline labels regions (segmentation's
// candidates, the container's inside); a region of a blob costs its runs, not its pixels.

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

namespace fge::pipeline::run_regions {

// A run type has int members y, x0, x1 (columns [x0, x1]) and parent (the union-find link, an
// index into the run list), as SegmentationScratch::Run has.

// Appends the runs of row `y` (`width` bytes, each 0 or 1), skipping 8 bytes at a time while they
// are all 0 (or all 1).
template <class Run>
void append_row(const std::uint8_t* in, int width, int y, std::vector<Run>& out) {
  auto word = [&](int at) {
    std::uint64_t u;
    std::memcpy(&u, in + at, 8);
    return u;
  };
  int x = 0;
  while (x < width) {
    while (x + 8 <= width && word(x) == 0) x += 8;
    while (x < width && !in[x]) ++x;
    if (x >= width) break;
    const int x0 = x;
    while (x + 8 <= width && word(x) == 0x0101010101010101ull) x += 8;
    while (x < width && in[x]) ++x;
    out.push_back({y, x0, x - 1, static_cast<int>(out.size())});
  }
}

template <class Run>
int find(std::vector<Run>& runs, int r) {
  while (runs[r].parent != r) r = runs[r].parent = runs[runs[r].parent].parent;
  return r;
}

// Joins runs of consecutive rows that touch: 4-connectivity (columns overlap) or 8-connectivity
// (columns overlap or meet at a corner). `row_start[y]` is the first run of row y (H + 1 entries).
// Every set's root is its first run in raster order.
template <class Run>
void join_rows(std::vector<Run>& runs, const std::vector<int>& row_start, int height, bool eight) {
  const int reach = eight ? 1 : 0;
  for (int y = 1; y < height; ++y) {
    int above = row_start[y - 1];
    for (int r = row_start[y]; r < row_start[y + 1]; ++r) {
      while (above < row_start[y] && runs[above].x1 + reach < runs[r].x0) ++above;
      for (int k = above; k < row_start[y] && runs[k].x0 <= runs[r].x1 + reach; ++k) {
        const int a = find(runs, k), b = find(runs, r);
        if (a != b) runs[std::max(a, b)].parent = std::min(a, b);
      }
    }
  }
}

}  // namespace fge::pipeline::run_regions
