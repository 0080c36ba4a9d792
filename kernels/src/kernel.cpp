#include "fge/kernels/kernel.h"

#include <string>

#include "fge/core/error.h"

namespace fge::kernels {

void PreparedKernel::decide(BinaryView image, Rect roi, std::uint8_t border,
                            std::span<const std::int32_t> thresholds,
                            std::span<Image<std::uint8_t>> decisions) {
  if (thresholds.size() != decisions.size())
    throw Error("kernel", "decide: " + std::to_string(thresholds.size()) + " thresholds for " +
                              std::to_string(decisions.size()) + " outputs");
  scratch_counts_.resize(decisions.size());
  count(image, roi, border, scratch_counts_);
  for (std::size_t i = 0; i < decisions.size(); ++i) {
    const Image<std::int32_t>& c = scratch_counts_[i];
    Image<std::uint8_t>& d = decisions[i];
    d.resize(c.width(), c.height());
    const std::int32_t t = thresholds[i];
    const std::size_t n = c.pixels().size();
    const std::int32_t* src = c.data();
    std::uint8_t* dst = d.data();
    for (std::size_t k = 0; k < n; ++k) dst[k] = src[k] >= t ? 1 : 0;
  }
}

void validate_masks(std::span<const Mask> masks, std::string_view kernel_name) {
  const std::string who = "kernel " + std::string(kernel_name);
  if (masks.empty()) throw Error(who, "no masks to prepare");
  for (std::size_t i = 0; i < masks.size(); ++i) {
    const Mask& m = masks[i];
    const std::string which = "mask " + std::to_string(i);
    if (m.width() <= 0 || m.height() <= 0) throw Error(who, which + " is empty (0 pixels)");
    if (m.width() % 2 == 0 || m.height() % 2 == 0)
      throw Error(who, which + " has even size " + std::to_string(m.width()) + "x" +
                           std::to_string(m.height()) + "; masks need odd sizes (centre anchor)");
    for (std::uint8_t v : m.pixels())
      if (v > 1) throw Error(who, which + " has a byte other than 0 or 1");
  }
}

void validate_run(BinaryView image, Size prepared_size, Rect roi, std::uint8_t border,
                  std::size_t outputs, std::size_t masks, std::string_view kernel_name) {
  const std::string who = "kernel " + std::string(kernel_name);
  if (image.width != prepared_size.width || image.height != prepared_size.height)
    throw Error(who, "image is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                         " but the kernel was prepared for " + std::to_string(prepared_size.width) +
                         "x" + std::to_string(prepared_size.height));
  if (roi.empty() || roi.x < 0 || roi.y < 0 || roi.right() > image.width ||
      roi.bottom() > image.height)
    throw Error(who, "region of interest " + std::to_string(roi.x) + "," + std::to_string(roi.y) +
                         "," + std::to_string(roi.width) + "x" + std::to_string(roi.height) +
                         " is empty or leaves the image");
  if (border > 1) throw Error(who, "border value must be 0 or 1");
  if (outputs != masks)
    throw Error(who, std::to_string(outputs) + " outputs for " + std::to_string(masks) + " masks");
}

}  // namespace fge::kernels
