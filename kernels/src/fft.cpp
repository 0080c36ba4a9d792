// Correlation by double-precision FFT (FFTW 3, real-to-complex), rounded to integers.
//
// Per call the thresholded window is transformed once and reused for all N masks:
// count_i = IFFT(conj(FFT(mask_i)) * FFT(window)), cost O((N + 1) * n log n) with n the padded
// window area, independent of mask size and density. The padded size is the window itself
// (rounded up to a 2^a 3^b 5^c 7^d size): correlation only reads forward of each output pixel,
// so nothing wraps around into the ROI. Mask spectra are cached per padded size within a memory
// budget (past it they are transformed per call).
//
// Exactness: every count is an integer in [0, A] (A = mask area). With unit roundoff u, an FFT of
// n points has relative error at most delta = log2(n) * eta, eta ~ (5 + sqrt 2) u (Higham,
// Accuracy and Stability of Numerical Algorithms, thm. 24.2; we take eta = 8u for the twiddles).
// For binary window x (||x||_2 <= sqrt n, ||x||_1 <= n) and mask y (||y||_2 = sqrt A,
// ||y||_1 = A) the error of the three transforms and the product is at most
//   delta * (2 sqrt(n) A + n sqrt(A)) + 2u sqrt(n) A
// in every output. We require that bound below 0.25 (rounding needs < 0.5) and check the
// worst-case window of the image in prepare(); at 640x480 with 129x129 masks it is ~1e-6.
// Beyond (with 129x129 full masks: windows of roughly 2*10^5 x 2*10^5 pixels) prepare() throws
// fge::Error. Each call also checks that
// every value lies within 0.25 of an integer, as a last guard.

#include <fftw3.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "factories.h"
#include "fge/core/error.h"
#include "window.h"

namespace fge::kernels {
namespace {

// FFTW's planner is not thread-safe; execution of a plan on new arrays is.
std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

struct FftwFree {
  void operator()(void* p) const { fftw_free(p); }
};
template <class T>
using FftwBuffer = std::unique_ptr<T[], FftwFree>;

template <class T>
FftwBuffer<T> fftw_buffer(std::size_t count) {
  auto* p = static_cast<T*>(fftw_malloc(sizeof(T) * (count ? count : 1)));
  if (!p) throw Error("kernel fft", "out of memory for " + std::to_string(count) + " FFT values");
  return FftwBuffer<T>(p);
}

// Worst-case absolute error of one correlation value (see the header comment).
double rounding_error_bound(double n, double area) {
  const double u = 0x1p-53;
  const double delta = std::ceil(std::log2(std::max(n, 2.0))) * 8.0 * u;
  return delta * (2.0 * std::sqrt(n) * area + n * std::sqrt(area)) + 2.0 * u * std::sqrt(n) * area;
}
constexpr double kRoundingLimit = 0.25;

// Mask spectra are cached up to this many bytes over all padded sizes of one prepared kernel.
constexpr std::size_t kSpectraBudgetBytes = std::size_t{256} << 20;

// Plans, buffers and (when within budget) mask spectra for one padded size.
struct PaddedSize {
  int width = 0;   // real columns
  int height = 0;  // rows
  std::size_t spectrum_count() const { return static_cast<std::size_t>(height) * (width / 2 + 1); }

  fftw_plan forward = nullptr;
  fftw_plan inverse = nullptr;
  FftwBuffer<double> real;
  FftwBuffer<fftw_complex> window_spectrum;
  FftwBuffer<fftw_complex> product;
  FftwBuffer<fftw_complex> mask_spectra;  // N spectra, or empty when over budget
  std::size_t bytes() const { return mask_spectra ? spectrum_count() * 16 * masks : 0; }
  std::size_t masks = 0;

  ~PaddedSize() {
    std::lock_guard lock(fftw_planner_mutex());
    if (forward) fftw_destroy_plan(forward);
    if (inverse) fftw_destroy_plan(inverse);
  }
};

class FftPrepared final : public PreparedKernel {
 public:
  FftPrepared(std::span<const Mask> masks, Size size)
      : size_(size), reach_(detail::stack_reach(masks)), masks_(masks.begin(), masks.end()) {}

  void count(BinaryView image, Rect roi, std::uint8_t border,
             std::span<Image<std::int32_t>> counts) override {
    validate_run(image, size_, roi, border, counts.size(), masks_.size(), "fft");
    const Rect window = detail::readable_window(roi, reach_);
    PaddedSize& padded = padded_size(detail::fft_friendly_size(window.width),
                                     detail::fft_friendly_size(window.height));
    const int pw = padded.width;
    const std::size_t real_count = static_cast<std::size_t>(pw) * padded.height;

    // The window, zero-padded to the FFT size, transformed once for all masks.
    window_bytes_.resize(static_cast<std::size_t>(window.width) * window.height);
    detail::copy_window(image, window, border, window_bytes_.data(), window.width);
    double* real = padded.real.get();
    std::memset(real, 0, sizeof(double) * real_count);
    for (int y = 0; y < window.height; ++y)
      for (int x = 0; x < window.width; ++x)
        real[static_cast<std::size_t>(y) * pw + x] = window_bytes_[static_cast<std::size_t>(y) * window.width + x];
    fftw_execute_dft_r2c(padded.forward, real, padded.window_spectrum.get());

    const std::size_t spectrum_count = padded.spectrum_count();
    const double scale = 1.0 / static_cast<double>(real_count);  // FFTW does not normalise
    for (std::size_t i = 0; i < masks_.size(); ++i) {
      const fftw_complex* mask_spectrum;
      if (padded.mask_spectra) {
        mask_spectrum = padded.mask_spectra.get() + i * spectrum_count;
      } else {
        transform_mask(padded, i, padded.product.get());
        mask_spectrum = padded.product.get();
      }
      // Correlation: conj(mask) * window, normalised here so the inverse gives counts directly.
      const fftw_complex* w = padded.window_spectrum.get();
      fftw_complex* prod = padded.product.get();
      for (std::size_t k = 0; k < spectrum_count; ++k) {
        const double mr = mask_spectrum[k][0], mi = -mask_spectrum[k][1];
        const double wr = w[k][0], wi = w[k][1];
        prod[k][0] = (mr * wr - mi * wi) * scale;
        prod[k][1] = (mr * wi + mi * wr) * scale;
      }
      fftw_execute_dft_c2r(padded.inverse, prod, real);

      Image<std::int32_t>& out = counts[i];
      out.resize(roi.width, roi.height);
      double worst = 0.0;
      for (int y = 0; y < roi.height; ++y) {
        const double* src = real + static_cast<std::size_t>(y) * pw;
        std::int32_t* dst = out.row(y);
        for (int x = 0; x < roi.width; ++x) {
          const double r = std::nearbyint(src[x]);
          worst = std::max(worst, std::fabs(src[x] - r));
          dst[x] = static_cast<std::int32_t>(r);
        }
      }
      if (!(worst < kRoundingLimit))
        throw Error("kernel fft", "a correlation value lies " + std::to_string(worst) +
                                      " from an integer; rounding is unsafe at this size");
    }
  }

 private:
  // mask i, placed at its offset in the padded window, transformed into `spectrum`.
  void transform_mask(PaddedSize& padded, std::size_t i, fftw_complex* spectrum) {
    const Mask& mask = masks_[i];
    const int column_offset = reach_.half_width - mask.width() / 2;
    const int row_offset = reach_.half_height - mask.height() / 2;
    double* real = padded.real.get();
    std::memset(real, 0, sizeof(double) * static_cast<std::size_t>(padded.width) * padded.height);
    for (int v = 0; v < mask.height(); ++v)
      for (int u = 0; u < mask.width(); ++u)
        real[static_cast<std::size_t>(v + row_offset) * padded.width + u + column_offset] = mask(u, v);
    fftw_execute_dft_r2c(padded.forward, real, spectrum);
  }

  PaddedSize& padded_size(int width, int height) {
    for (auto it = sizes_.begin(); it != sizes_.end(); ++it)
      if (it->width == width && it->height == height) {
        sizes_.splice(sizes_.begin(), sizes_, it);  // most recently used first
        return sizes_.front();
      }
    sizes_.emplace_front();
    PaddedSize& p = sizes_.front();
    p.width = width;
    p.height = height;
    p.masks = masks_.size();
    const std::size_t spectrum_count = p.spectrum_count();
    p.real = fftw_buffer<double>(static_cast<std::size_t>(width) * height);
    p.window_spectrum = fftw_buffer<fftw_complex>(spectrum_count);
    p.product = fftw_buffer<fftw_complex>(spectrum_count);
    {
      // FFTW_ESTIMATE: the same algorithm every run, and planning does not touch the buffers.
      std::lock_guard lock(fftw_planner_mutex());
      p.forward = fftw_plan_dft_r2c_2d(height, width, p.real.get(), p.window_spectrum.get(),
                                       FFTW_ESTIMATE);
      p.inverse = fftw_plan_dft_c2r_2d(height, width, p.product.get(), p.real.get(), FFTW_ESTIMATE);
    }
    if (!p.forward || !p.inverse) throw Error("kernel fft", "FFTW could not plan this size");
    // Cache the mask spectra when they fit the budget, dropping least recently used sizes.
    const std::size_t need = spectrum_count * sizeof(fftw_complex) * masks_.size();
    if (need <= kSpectraBudgetBytes) {
      std::size_t used = 0;
      for (const PaddedSize& s : sizes_) used += s.bytes();
      while (used + need > kSpectraBudgetBytes && sizes_.size() > 1) {
        used -= sizes_.back().bytes();
        sizes_.pop_back();
      }
      p.mask_spectra = fftw_buffer<fftw_complex>(spectrum_count * masks_.size());
      for (std::size_t i = 0; i < masks_.size(); ++i)
        transform_mask(p, i, p.mask_spectra.get() + i * spectrum_count);
    }
    return p;
  }

  Size size_;
  detail::StackReach reach_;
  std::vector<Mask> masks_;
  std::list<PaddedSize> sizes_;
  std::vector<std::uint8_t> window_bytes_;
};

class FftKernel final : public Kernel {
 public:
  std::string_view name() const override { return "fft"; }
  std::string_view description() const override {
    return "FFTW double-precision correlation, rounded, O((N + 1) * n log n), n = padded window";
  }
  std::unique_ptr<PreparedKernel> prepare(std::span<const Mask> masks, Size image_size,
                                          const KernelOptions&) const override {
    validate_masks(masks, name());
    // The largest window any ROI of this image can have, at its padded size.
    const detail::StackReach reach = detail::stack_reach(masks);
    const double n =
        static_cast<double>(detail::fft_friendly_size(image_size.width + 2 * reach.half_width)) *
        detail::fft_friendly_size(image_size.height + 2 * reach.half_height);
    std::int64_t area = 0;
    for (const Mask& m : masks) area = std::max(area, detail::mask_area(m));
    const double bound = rounding_error_bound(n, static_cast<double>(area));
    if (!(bound < kRoundingLimit))
      throw Error("kernel fft",
                  "image " + std::to_string(image_size.width) + "x" +
                      std::to_string(image_size.height) + " with masks of up to " +
                      std::to_string(area) + " pixels: double-precision FFT rounding error bound " +
                      std::to_string(bound) + " is not below " + std::to_string(kRoundingLimit) +
                      ", counts would not be exact; use kernel integral or fast");
    return std::make_unique<FftPrepared>(masks, image_size);
  }
};

}  // namespace

std::unique_ptr<Kernel> make_fft_kernel() { return std::make_unique<FftKernel>(); }

}  // namespace fge::kernels
