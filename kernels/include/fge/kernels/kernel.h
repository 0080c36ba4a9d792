#pragma once
// The count step of the method (paper eq. 10-11, ALGORITHM.md section 4) behind one interface.
//
//   count_i(x, y) = sum over (u, v) of mask_i(u, v) * image(x + u - cx_i, y + v - cy_i)
//
// for every position (x, y) of a region of interest, where (cx_i, cy_i) is the centre pixel of
// mask i (odd width and height) and pixels outside the image read as `border` (0 or 1).
// `naive` is the definition; every other kernel is a schedule that must reproduce it integer for
// integer (or, for decision-only kernels, decision for decision).
//
// Shape of use (prepare once, run many):
//   auto prepared = kernel.prepare(masks, image_size, options);   // packed masks, plans, runs
//   prepared->count(image, roi, border, counts);                  // per threshold image
//   prepared->decide(image, roi, border, thresholds, decisions);  // what the pipeline calls

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fge/core/image.h"

namespace fge::kernels {

// A binary image: one byte a pixel, each 0 or 1.
using BinaryView = ImageView<const std::uint8_t>;

// One gripper mask at one orientation: odd width and height, anchored at its centre pixel,
// each byte 0 or 1.
using Mask = Image<std::uint8_t>;

struct KernelOptions {
  // Threads a kernel may use inside one call (1 = the calling thread only). Results never depend
  // on it.
  int threads = 1;
};

// A kernel prepared for one stack of masks (the N orientations of one gripper region) and one
// image size. Not thread-safe: one prepared kernel per thread.
class PreparedKernel {
 public:
  virtual ~PreparedKernel() = default;

  // counts[i] is resized to roi.width x roi.height and receives count_i over the ROI;
  // counts[i](x - roi.x, y - roi.y) is the count at image position (x, y).
  // The ROI must lie inside the image; the image must have the prepared size.
  // A kernel reads only image pixels inside the ROI grown by each mask's half-size (clipped to
  // the image): the caller may leave every other pixel stale (the pipeline thresholds only that
  // window per candidate), so a kernel must never let them influence a result.
  // Decision-only kernels throw fge::Error here (see Kernel::computes_counts()).
  virtual void count(BinaryView image, Rect roi, std::uint8_t border,
                     std::span<Image<std::int32_t>> counts) = 0;

  // decisions[i] is resized to the ROI and receives 1 where count_i >= thresholds[i], else 0.
  // The default counts, then compares; kernels that can decide faster override it.
  virtual void decide(BinaryView image, Rect roi, std::uint8_t border,
                      std::span<const std::int32_t> thresholds,
                      std::span<Image<std::uint8_t>> decisions);

 protected:
  std::vector<Image<std::int32_t>> scratch_counts_;
};

class Kernel {
 public:
  virtual ~Kernel() = default;
  virtual std::string_view name() const = 0;
  // One line for --help and reports: the method and its cost model.
  virtual std::string_view description() const = 0;
  // False for kernels that only compute decisions (count >= threshold), not counts.
  virtual bool computes_counts() const { return true; }
  // Throws fge::Error for masks of even size, masks whose bytes are not 0/1, an empty mask
  // stack, or an image size this kernel cannot handle exactly (saying why).
  virtual std::unique_ptr<PreparedKernel> prepare(std::span<const Mask> masks, Size image_size,
                                                  const KernelOptions& options = {}) const = 0;
};

// Checks the arguments every kernel shares; throws fge::Error naming the problem.
void validate_masks(std::span<const Mask> masks, std::string_view kernel_name);
void validate_run(BinaryView image, Size prepared_size, Rect roi, std::uint8_t border,
                  std::size_t outputs, std::size_t masks, std::string_view kernel_name);

}  // namespace fge::kernels
