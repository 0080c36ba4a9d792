// One bit a pixel, 64 pixels a word: count = sum of popcount(window word AND shifted mask word).
// The window is packed once per call; each mask is packed in prepare() once for each of the 64
// bit shifts a position can have inside a word, keeping only its non-zero words, so
// count(x, y) costs one AND + popcount per non-zero mask word (about mask_height *
// ceil(mask_width / 64 + 1)), independent of density and of the image.

#include <bit>
#include <cstdint>
#include <memory>
#include <vector>

#include "factories.h"
#include "window.h"

namespace fge::kernels {
namespace {

// One non-zero word of a shifted mask: AND it with window word (output row start + offset).
struct MaskWord {
  std::ptrdiff_t offset = 0;
  std::uint64_t bits = 0;
};

// A mask packed for one bit shift s: mask column u sits at bit s + u of its row's words.
struct ShiftedMask {
  std::vector<MaskWord> words;
};

// The hot loop, cloned for CPUs with and without the POPCNT instruction (picked at load time).
__attribute__((target_clones("popcnt", "default"))) void count_row(
    const std::uint64_t* window_row, const ShiftedMask* shifts, int column_offset, int width,
    std::int32_t* out) {
  for (int x = 0; x < width; ++x) {
    const int p = x + column_offset;  // window column of mask column 0
    const ShiftedMask& mask = shifts[p & 63];
    const std::uint64_t* base = window_row + (p >> 6);
    std::int32_t sum = 0;
    for (const MaskWord& w : mask.words) sum += __builtin_popcountll(base[w.offset] & w.bits);
    out[x] = sum;
  }
}

class BitandPrepared final : public PreparedKernel {
 public:
  BitandPrepared(std::span<const Mask> masks, Size size)
      : size_(size), reach_(detail::stack_reach(masks)) {
    for (const Mask& m : masks) masks_.push_back(m);
    // One row pitch for every ROI: the widest window this image allows, so the masks' word
    // offsets can be fixed here, once.
    words_per_row_ = (size.width + 2 * reach_.half_width + 63) / 64 + 1;
    pack_masks();
  }

  void count(BinaryView image, Rect roi, std::uint8_t border,
             std::span<Image<std::int32_t>> counts) override {
    validate_run(image, size_, roi, border, counts.size(), masks_.size(), "bitand");
    const Rect window = detail::readable_window(roi, reach_);
    const std::ptrdiff_t words_per_row = words_per_row_;
    window_bits_.resize(static_cast<std::size_t>(words_per_row) * window.height);
    detail::pack_window(image, window, border, window_bits_.data(), words_per_row);
    for (std::size_t i = 0; i < masks_.size(); ++i) {
      const Mask& mask = masks_[i];
      const int column_offset = reach_.half_width - mask.width() / 2;
      const int row_offset = reach_.half_height - mask.height() / 2;
      Image<std::int32_t>& out = counts[i];
      out.resize(roi.width, roi.height);
      for (int y = 0; y < roi.height; ++y)
        count_row(window_bits_.data() + (y + row_offset) * words_per_row, shifted_[i].data(),
                  column_offset, roi.width, out.row(y));
    }
  }

 private:
  void pack_masks() {
    const std::ptrdiff_t words_per_row = words_per_row_;
    shifted_.assign(masks_.size(), std::vector<ShiftedMask>(64));
    for (std::size_t i = 0; i < masks_.size(); ++i) {
      const Mask& mask = masks_[i];
      for (int s = 0; s < 64; ++s) {
        std::vector<MaskWord>& words = shifted_[i][s].words;
        for (int v = 0; v < mask.height(); ++v) {
          const int word_count = (s + mask.width() + 63) / 64;
          for (int k = 0; k < word_count; ++k) {
            std::uint64_t bits = 0;
            for (int b = 0; b < 64; ++b) {
              const int u = k * 64 + b - s;
              if (u >= 0 && u < mask.width() && mask(u, v)) bits |= 1ull << b;
            }
            if (bits) words.push_back({v * words_per_row + k, bits});
          }
        }
      }
    }
  }

  Size size_;
  detail::StackReach reach_;
  std::vector<Mask> masks_;
  std::vector<std::vector<ShiftedMask>> shifted_;
  std::ptrdiff_t words_per_row_ = 0;
  std::vector<std::uint64_t> window_bits_;
};

class BitandKernel final : public Kernel {
 public:
  std::string_view name() const override { return "bitand"; }
  std::string_view description() const override {
    return "bit-packed AND + popcount, O(roi_area * mask_height * (mask_width / 64 + 1) * N)";
  }
  std::unique_ptr<PreparedKernel> prepare(std::span<const Mask> masks, Size image_size,
                                          const KernelOptions&) const override {
    validate_masks(masks, name());
    return std::make_unique<BitandPrepared>(masks, image_size);
  }
};

}  // namespace

std::unique_ptr<Kernel> make_bitand_kernel() { return std::make_unique<BitandKernel>(); }

}  // namespace fge::kernels
