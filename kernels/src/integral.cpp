// Row-prefix sums over the window, evaluated over each mask's row runs (precomputed in prepare):
// count(x, y) = sum over runs of prefix[row][x + start + length] - prefix[row][x + start].
// Exact for any rotated mask; cost O(window area + roi_area * runs * N), independent of density.

#include <cstdint>
#include <memory>
#include <vector>

#include "factories.h"
#include "window.h"

namespace fge::kernels {
namespace {

class IntegralPrepared final : public PreparedKernel {
 public:
  IntegralPrepared(std::span<const Mask> masks, Size size)
      : size_(size), reach_(detail::stack_reach(masks)) {
    for (const Mask& m : masks) runs_.push_back(detail::row_runs(m, reach_));
  }

  void count(BinaryView image, Rect roi, std::uint8_t border,
             std::span<Image<std::int32_t>> counts) override {
    validate_run(image, size_, roi, border, counts.size(), runs_.size(), "integral");
    const Rect window = detail::readable_window(roi, reach_);
    window_bytes_.resize(static_cast<std::size_t>(window.width) * window.height);
    detail::copy_window(image, window, border, window_bytes_.data(), window.width);
    // prefix[y][x] = number of set window pixels in row y left of column x.
    const std::ptrdiff_t stride = window.width + 1;
    prefix_.resize(static_cast<std::size_t>(stride) * window.height);
    for (int y = 0; y < window.height; ++y) {
      const std::uint8_t* src = window_bytes_.data() + static_cast<std::ptrdiff_t>(y) * window.width;
      std::int32_t* p = prefix_.data() + y * stride;
      p[0] = 0;
      for (int x = 0; x < window.width; ++x) p[x + 1] = p[x] + src[x];
    }
    for (std::size_t i = 0; i < runs_.size(); ++i) {
      Image<std::int32_t>& out = counts[i];
      out.resize(roi.width, roi.height);
      for (int y = 0; y < roi.height; ++y) {
        std::int32_t* o = out.row(y);
        for (int x = 0; x < roi.width; ++x) o[x] = 0;
        for (const detail::RowRun& run : runs_[i]) {
          const std::int32_t* first = prefix_.data() + (y + run.row) * stride + run.start;
          const std::int32_t* last = first + run.length;
          for (int x = 0; x < roi.width; ++x) o[x] += last[x] - first[x];
        }
      }
    }
  }

 private:
  Size size_;
  detail::StackReach reach_;
  std::vector<std::vector<detail::RowRun>> runs_;
  std::vector<std::uint8_t> window_bytes_;
  std::vector<std::int32_t> prefix_;
};

class IntegralKernel final : public Kernel {
 public:
  std::string_view name() const override { return "integral"; }
  std::string_view description() const override {
    return "row-prefix sums over mask row runs, O(window_area + roi_area * runs * N)";
  }
  std::unique_ptr<PreparedKernel> prepare(std::span<const Mask> masks, Size image_size,
                                          const KernelOptions&) const override {
    validate_masks(masks, name());
    return std::make_unique<IntegralPrepared>(masks, image_size);
  }
};

}  // namespace

std::unique_ptr<Kernel> make_integral_kernel() { return std::make_unique<IntegralKernel>(); }

}  // namespace fge::kernels
