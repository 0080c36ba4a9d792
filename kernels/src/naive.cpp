// The reference kernel: the definition of the count map (ALGORITHM.md section 4), as plain loops.
// Kept short and obviously right; every other kernel is checked against it.

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "factories.h"

namespace fge::kernels {
namespace {

class NaivePrepared final : public PreparedKernel {
 public:
  NaivePrepared(std::span<const Mask> masks, Size size) : size_(size) {
    // The set pixels of each mask as offsets from its centre pixel (u - cx, v - cy).
    for (const Mask& mask : masks) {
      std::vector<std::pair<int, int>> offsets;
      for (int v = 0; v < mask.height(); ++v)
        for (int u = 0; u < mask.width(); ++u)
          if (mask(u, v)) offsets.emplace_back(u - mask.width() / 2, v - mask.height() / 2);
      offsets_.push_back(std::move(offsets));
    }
  }

  void count(BinaryView image, Rect roi, std::uint8_t border,
             std::span<Image<std::int32_t>> counts) override {
    validate_run(image, size_, roi, border, counts.size(), offsets_.size(), "naive");
    for (std::size_t i = 0; i < offsets_.size(); ++i) {
      Image<std::int32_t>& out = counts[i];
      out.resize(roi.width, roi.height);
      for (int y = roi.y; y < roi.bottom(); ++y) {
        for (int x = roi.x; x < roi.right(); ++x) {
          std::int32_t sum = 0;
          for (const auto& [du, dv] : offsets_[i]) {
            const int ix = x + du;
            const int iy = y + dv;
            const bool inside = ix >= 0 && iy >= 0 && ix < image.width && iy < image.height;
            sum += inside ? image(ix, iy) : border;
          }
          out(x - roi.x, y - roi.y) = sum;
        }
      }
    }
  }

 private:
  std::vector<std::vector<std::pair<int, int>>> offsets_;
  Size size_;
};

class NaiveKernel final : public Kernel {
 public:
  std::string_view name() const override { return "naive"; }
  std::string_view description() const override {
    return "reference: direct loops, O(roi_area * mask_area * N)";
  }
  std::unique_ptr<PreparedKernel> prepare(std::span<const Mask> masks, Size image_size,
                                          const KernelOptions&) const override {
    validate_masks(masks, name());
    return std::make_unique<NaivePrepared>(masks, image_size);
  }
};

}  // namespace

std::unique_ptr<Kernel> make_naive_kernel() { return std::make_unique<NaiveKernel>(); }

}  // namespace fge::kernels
