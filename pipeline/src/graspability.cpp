#include "fge/pipeline/graspability.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/core/parallel.h"
#include "fge/kernels/registry.h"
#include "fge/pipeline/graspability_stages.h"

namespace fge::pipeline {

// =============================================================================================
// The stages (graspability_stages.h).

namespace stages {

Rect combine(const std::uint8_t* contact, const std::uint8_t* collide, int width, int height,
             std::uint8_t* graspable) {
  int bx0 = width, bx1 = -1, by0 = height, by1 = -1;
  for (int y = 0; y < height; ++y) {
    std::uint8_t any = 0;
    const std::size_t row = static_cast<std::size_t>(y) * width;
    std::uint8_t* b = graspable + row;
    const std::uint8_t* ct = contact + row;
    if (collide) {
      const std::uint8_t* cl = collide + row;
      for (int x = 0; x < width; ++x) any |= b[x] = ct[x] & (cl[x] ^ 1);
    } else {
      for (int x = 0; x < width; ++x) any |= b[x] = ct[x];
    }
    if (!any) continue;
    by0 = std::min(by0, y), by1 = y;
    int first = 0, last = width - 1;
    while (!b[first]) ++first;
    while (!b[last]) --last;
    bx0 = std::min(bx0, first), bx1 = std::max(bx1, last);
  }
  if (by1 < 0) return {};
  return {bx0, by0, bx1 - bx0 + 1, by1 - by0 + 1};
}

Span allowed_span(const AllowedRow& row, int x0, int x1) {
  int a = x0, e = x1 - 1;
  const std::uint8_t* ws = row.workspace;
  const std::uint8_t* al = row.allowed_by;
  if (row.vacuum) {
    while (a <= e && !(al[a] && ws[a])) ++a;
    while (e >= a && !(al[e] && ws[e])) --e;
  } else if (al) {
    while (a <= e && (al[a] || !ws[a])) ++a;
    while (e >= a && (al[e] || !ws[e])) --e;
  } else {
    while (a <= e && !ws[a]) ++a;
    while (e >= a && !ws[e]) --e;
  }
  return {a, e + 1};
}

GaussianSmoother::GaussianSmoother(double sigma_px, bool use_pattern_table) {
  if (sigma_px <= 0) {
    weights_ = {1.0f};
  } else {
    radius_ = static_cast<int>(std::ceil(3.0 * sigma_px));
    std::vector<double> w(2 * radius_ + 1);
    double sum = 0;
    for (int k = -radius_; k <= radius_; ++k) sum += w[k + radius_] = std::exp(-0.5 * k * k / (sigma_px * sigma_px));
    weights_.resize(w.size());
    for (std::size_t k = 0; k < w.size(); ++k) weights_[k] = static_cast<float>(w[k] / sum);
  }
  // Sums of every pattern of taps, each added in tap order from 0.0f (the direct pass's order),
  // when the table is small (up to 2^13 floats: sigma up to 2 px).
  if (use_pattern_table && weights_.size() <= 13) {
    const std::size_t taps = weights_.size();
    pattern_sums_.assign(std::size_t{1} << taps, 0.0f);
    for (std::size_t p = 0; p < pattern_sums_.size(); ++p) {
      float sum = 0.0f;
      for (std::size_t j = 0; j < taps; ++j) sum += weights_[j] * static_cast<float>((p >> j) & 1);
      pattern_sums_[p] = sum;
    }
  }
}

void GaussianSmoother::horizontal(const std::uint8_t* b, int width, int x0, int x1, float* dst,
                                  std::uint8_t* padded) const {
  const int gr = radius_;
  if (!pattern_sums_.empty()) {
    // The row with gr zeros either side, so every window reads inside it. A term of a 0 pixel is
    // an exact +0 and changes nothing, so the table's sum is the direct pass's sum.
    std::fill(padded, padded + gr, 0);
    std::copy(b, b + width, padded + gr);
    std::fill(padded + gr + width, padded + 2 * gr + width, 0);
    // Bit j of p = pixel x - gr + j, i.e. padded[x + j].
    std::uint32_t p = 0;
    for (int j = 0; j < 2 * gr; ++j) p |= static_cast<std::uint32_t>(padded[x0 + j]) << j;
    const float* sums = pattern_sums_.data();
    for (int x = x0; x < x1; ++x) {
      p |= static_cast<std::uint32_t>(padded[x + 2 * gr]) << (2 * gr);
      dst[x] = sums[p];
      p >>= 1;
    }
    return;
  }
  // Zero padding: terms outside the row are exact zeros and skipped.
  std::fill(dst + x0, dst + x1, 0.0f);
  for (int k = -gr; k <= gr; ++k) {
    const float wk = weights_[k + gr];
    const int xa = std::max(x0, -k), xb = std::min(x1, width - k);
    for (int x = xa; x < xb; ++x) dst[x] += wk * static_cast<float>(b[x + k]);
  }
}

void GaussianSmoother::vertical(const float* rows, std::size_t stride, int y, int k0, int k1, int x0, int x1,
                                float* out) const {
  // Each value from 0.0f, terms added in k order, kept in registers over 8-pixel blocks (the
  // same operations as accumulating row by row in memory).
  const float* wt = weights_.data();
  const int gr = radius_;
  int xb = x0;
  for (; xb + 8 <= x1; xb += 8) {
    float acc[8] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    for (int k = k0; k <= k1; ++k) {
      const float wk = wt[k + gr];
      const float* src = rows + static_cast<std::size_t>(y + k) * stride + xb;
      for (int j = 0; j < 8; ++j) acc[j] += wk * src[j];
    }
    for (int j = 0; j < 8; ++j) out[xb + j] = acc[j];
  }
  for (; xb < x1; ++xb) {
    float acc = 0.0f;
    for (int k = k0; k <= k1; ++k) acc += wt[k + gr] * rows[static_cast<std::size_t>(y + k) * stride + xb];
    out[xb] = acc;
  }
}

void GaussianSmoother::smooth(const Image<std::uint8_t>& binary, Image<float>& rows, Image<float>& out) const {
  const int W = binary.width(), H = binary.height();
  out.reset(W, H, 0.0f);
  int x0 = W, y0 = H, x1 = -1, y1 = -1;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (binary(x, y)) {
        x0 = std::min(x0, x), x1 = std::max(x1, x);
        y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
  if (x1 < 0) return;
  // G is exactly 0 outside the nonzero box grown by the radius.
  const Rect nonzero{x0, y0, x1 - x0 + 1, y1 - y0 + 1};
  const int r = radius_;
  const Rect grown = intersect({x0 - r, y0 - r, nonzero.width + 2 * r, nonzero.height + 2 * r}, {0, 0, W, H});
  rows.resize(W, H);
  std::vector<std::uint8_t> padded(static_cast<std::size_t>(W) + 2 * r);
  for (int y = nonzero.y; y < nonzero.bottom(); ++y)
    horizontal(binary.row(y), W, grown.x, grown.right(), rows.row(y), padded.data());
  for (int y = grown.y; y < grown.bottom(); ++y)
    vertical(rows.data(), static_cast<std::size_t>(W), y, std::max(-r, nonzero.y - y),
             std::min(r, nonzero.bottom() - 1 - y), grown.x, grown.right(), out.row(y));
}

void PeakSearch::scan_row(const float* g, int x0, int x1, int y, int orientation, const AllowedRow& allowed,
                          std::uint8_t* graspable_row) {
  // A row whose largest f lies below best - tolerance can add no peak.
  float row_max = 0.0f;
  for (int x = x0; x < x1; ++x) row_max = std::max(row_max, allowed(x) ? g[x] : 0.0f);
  if (row_max <= 0.0f) return;
  if (graspable_row)
    for (int x = x0; x < x1; ++x) graspable_row[x] |= (allowed(x) && g[x] > 0.0f) ? 1 : 0;
  if (static_cast<double>(row_max) < best_ - tolerance_) return;
  for (int x = x0; x < x1; ++x) {
    if (!allowed(x)) continue;
    const double f = g[x];
    if (f <= 0.0) continue;
    if (f < best_ - tolerance_) continue;
    if (f > best_) best_ = f;
    peaks_.push_back({x, y, orientation, f});
  }
}

void PeakSearch::prune() {
  std::erase_if(peaks_, [&](const Peak& p) { return p.f < best_ - tolerance_; });
}

const Peak* PeakSearch::choose(Eigen::Vector2d centroid, Eigen::Vector2i roi_origin) {
  prune();
  // Peaks are in orientation, then raster order: the first of equal distance wins.
  const Peak* chosen = nullptr;
  double chosen_d2 = 0;
  for (const Peak& p : peaks_) {
    const double dx = roi_origin.x() + p.x - centroid.x(), dy = roi_origin.y() + p.y - centroid.y();
    const double d2 = dx * dx + dy * dy;
    if (!chosen || d2 < chosen_d2) {
      chosen = &p;
      chosen_d2 = d2;
    }
  }
  return chosen;
}

}  // namespace stages

// =============================================================================================
// Configuration.

namespace {

constexpr double kMaxSigmaPx = 100.0;

std::string fmt(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}

template <class T>
void copy_window(const Image<T>& image, Rect window, Image<T>& out) {
  out.resize(window.width, window.height);
  for (int y = 0; y < window.height; ++y)
    std::copy(image.row(window.y + y) + window.x, image.row(window.y + y) + window.right(), out.row(y));
}

}  // namespace

const char* to_string(SigmaUnit u) {
  switch (u) {
    case SigmaUnit::px: return "px";
    case SigmaUnit::mm: return "mm";
    case SigmaUnit::contact_width: return "contact_width";
  }
  return "px";
}

void validate(const GraspabilityConfig& c) {
  if (c.orientations < 1) throw Error("--orientations", "N must be at least 1, got " + std::to_string(c.orientations));
  if (c.orientations > 720) throw Error("--orientations", "N must be at most 720");
  if (c.threads < 1 || c.threads > 256) throw Error("--threads", "must be between 1 and 256");
  if (c.kernel_threads < 1 || c.kernel_threads > 256) throw Error("--kernel-threads", "must be between 1 and 256");
  const double sigma_limit = c.gaussian_sigma_unit == SigmaUnit::px ? kMaxSigmaPx
                             : c.gaussian_sigma_unit == SigmaUnit::mm ? 1000.0
                                                                      : 10.0;
  if (!(c.gaussian_sigma >= 0) || !(c.gaussian_sigma <= sigma_limit))
    throw Error("--sigma", "Gaussian sigma must lie in [0, " + fmt(sigma_limit) + "] " +
                               (c.gaussian_sigma_unit == SigmaUnit::contact_width ? "contact widths"
                                                                                  : to_string(c.gaussian_sigma_unit)) +
                               ", got " + fmt(c.gaussian_sigma));
  if (!(c.tie_tolerance >= 0) || !(c.tie_tolerance <= 1))
    throw Error("--tie-tolerance", "must lie in [0, 1] (scores lie in [0, 1]), got " + fmt(c.tie_tolerance));
  if (!(c.contact_min_share >= 0) || !(c.contact_min_share <= 1))
    throw Error("--contact-share", "must lie in [0, 1] (a share of the contact region), got " + fmt(c.contact_min_share));
  if (!std::isfinite(c.floor_clearance_mm)) throw Error("graspability.floor_clearance_mm", "must be finite");
  if (!(c.max_shadow_mm >= 0) || !std::isfinite(c.max_shadow_mm))
    throw Error("graspability.max_shadow_mm", "must be a length >= 0 mm (0 = every unmeasured pixel an obstacle)");
  if ((c.vacuum_max_plane_rms_mm && !(*c.vacuum_max_plane_rms_mm >= 0)) || !(c.vacuum_max_tilt_deg >= 0) ||
      !std::isfinite(c.vacuum_max_tilt_deg))
    throw Error("graspability.vacuum_*", "limits must be non-negative");
  kernels::find_kernel(c.kernel);
}

nlohmann::json to_json(const GraspabilityConfig& c) {
  return {{"orientations", c.orientations},
          {"kernel", c.kernel},
          {"kernel_threads", c.kernel_threads},
          {"threads", c.threads},
          {"gaussian_sigma", c.gaussian_sigma},
          {"gaussian_sigma_unit", to_string(c.gaussian_sigma_unit)},
          {"invalid_is_collision", c.invalid_is_collision},
          {"border_is_collision", c.border_is_collision},
          {"max_shadow_mm", c.max_shadow_mm},
          {"floor_clearance_mm", c.floor_clearance_mm},
          {"tie_tolerance", c.tie_tolerance},
          {"contact_min_share", c.contact_min_share},
          {"vacuum_max_plane_rms_mm", auto_to_json(c.vacuum_max_plane_rms_mm)},
          {"vacuum_max_tilt_deg", c.vacuum_max_tilt_deg}};
}

void from_json(const nlohmann::json& j, GraspabilityConfig& c, const std::string& source) {
  json::ObjectReader r(j, source, "graspability");
  r.read("orientations", c.orientations)
      .read("kernel", c.kernel)
      .read("kernel_threads", c.kernel_threads)
      .read("threads", c.threads)
      .read("gaussian_sigma", c.gaussian_sigma)
      .choice("gaussian_sigma_unit", c.gaussian_sigma_unit,
              {{"px", SigmaUnit::px}, {"mm", SigmaUnit::mm}, {"contact_width", SigmaUnit::contact_width}})
      .read("invalid_is_collision", c.invalid_is_collision)
      .read("border_is_collision", c.border_is_collision)
      .read("max_shadow_mm", c.max_shadow_mm)
      .read("floor_clearance_mm", c.floor_clearance_mm)
      .read("tie_tolerance", c.tie_tolerance)
      .read("contact_min_share", c.contact_min_share)
      .read("vacuum_max_tilt_deg", c.vacuum_max_tilt_deg);
  read_auto(r, "vacuum_max_plane_rms_mm", c.vacuum_max_plane_rms_mm);
  r.finish();
}

double vacuum_flatness_limit_mm(const GraspabilityConfig& config, const Candidate& c) {
  return config.vacuum_max_plane_rms_mm.value_or(auto_vacuum_flatness_mm(c.noise_sigma_mm));
}

double gaussian_sigma_px(const GraspabilityConfig& c, const GripperModel& gripper) {
  double sigma = c.gaussian_sigma;
  if (c.gaussian_sigma_unit == SigmaUnit::mm) sigma = c.gaussian_sigma / gripper.pitch_mm;
  if (c.gaussian_sigma_unit == SigmaUnit::contact_width)
    sigma = c.gaussian_sigma * gripper.contact_width_mm / gripper.pitch_mm;
  if (!(sigma >= 0) || !(sigma <= kMaxSigmaPx))
    throw Error("--sigma", fmt(c.gaussian_sigma) + " " + to_string(c.gaussian_sigma_unit) + " is " + fmt(sigma) +
                               " px at pitch " + fmt(gripper.pitch_mm) + " mm/px, more than " + fmt(kMaxSigmaPx) +
                               " px");
  return sigma;
}

std::vector<std::int32_t> contact_thresholds(const GraspabilityConfig& c, const GripperModel& gripper,
                                             int candidate_area_px) {
  std::vector<std::int32_t> t = gripper.contact_threshold;
  if (c.contact_min_share <= 0 || gripper.description.target != TargetFunction::multi_finger) return t;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const std::int32_t region = std::min(gripper.contact_area.at(i), std::max(candidate_area_px, 0));
    // The tolerance keeps 0.1 * 90 at 9, not 10.
    const auto share = static_cast<std::int32_t>(std::ceil(c.contact_min_share * region - 1e-9));
    t[i] = std::max(t[i], share);
  }
  return t;
}

bool counts_collision(const GripperModel& gripper) {
  return gripper.has_collision() && gripper.description.target != TargetFunction::vacuum;
}

double depth_below_surface(const Candidate& c, const GripperModel& gripper, const GraspabilityConfig& config) {
  const double d = gripper.description.depth_mm;
  if (config.floor_clearance_mm < 0) return d;
  return std::clamp(c.surface_height_mm - config.floor_clearance_mm, 0.0, d);
}

CandidateSearch candidate_search(const Candidate& c, const GripperModel& gripper, Size image_size,
                                 const GraspabilityConfig& config) {
  const Rect image{0, 0, image_size.width, image_size.height};
  const int r = gripper.radius_px();
  CandidateSearch s;
  s.roi = intersect({c.bounds.x - r, c.bounds.y - r, c.bounds.width + 2 * r, c.bounds.height + 2 * r}, image);
  s.window = intersect({s.roi.x - r, s.roi.y - r, s.roi.width + 2 * r, s.roi.height + 2 * r}, image);
  s.surface_height_mm = c.surface_height_mm;
  s.depth_below_surface_mm = depth_below_surface(c, gripper, config);
  s.counts_collision = pipeline::counts_collision(gripper);
  s.max_shadow_px = max_shadow_px(config, gripper.pitch_mm);
  s.contact_threshold = contact_thresholds(config, gripper, c.area_px);
  return s;
}

std::string skip_reason(const Candidate& c, const GripperModel& gripper, const GraspabilityConfig& config) {
  if (gripper.description.target != TargetFunction::vacuum) return "";
  const double flatness = vacuum_flatness_limit_mm(config, c);
  if (flatness > 0 && c.plane_rms_mm > flatness)
    return "not flat enough for a pad: plane RMS " + std::to_string(c.plane_rms_mm) + " mm > " +
           std::to_string(flatness) + " mm";
  if (config.vacuum_max_tilt_deg > 0 && c.tilt_deg > config.vacuum_max_tilt_deg)
    return "face tilted " + std::to_string(c.tilt_deg) + " degrees";
  return "";
}

void threshold_contact(const HeightMap& map, double h, Rect window, Image<std::uint8_t>& contact) {
  const float hf = static_cast<float>(h);
  for (int y = window.y; y < window.bottom(); ++y) {
    const float* height = map.height.row(y);
    const std::uint8_t* valid = map.valid.row(y);
    std::uint8_t* dst = contact.row(y);
    for (int x = window.x; x < window.right(); ++x) dst[x] = (valid[x] && height[x] >= hf) ? 1 : 0;
  }
}

int max_shadow_px(const GraspabilityConfig& c, double pitch_mm) {
  if (!(c.max_shadow_mm > 0) || !(pitch_mm > 0)) return 0;
  return static_cast<int>(std::min(std::floor(c.max_shadow_mm / pitch_mm), 1e9));
}

void threshold_collision(const HeightMap& map, double h_minus_d, bool invalid_is_collision, int max_shadow_px,
                         Rect window, Image<std::uint8_t>& collision) {
  const float hf = static_cast<float>(h_minus_d);
  const std::uint8_t invalid = invalid_is_collision ? 1 : 0;
  const int W = map.height.width();
  for (int y = window.y; y < window.bottom(); ++y) {
    const float* height = map.height.row(y);
    const std::uint8_t* valid = map.valid.row(y);
    std::uint8_t* dst = collision.row(y);
    for (int x = window.x; x < window.right(); ++x) dst[x] = valid[x] ? (height[x] >= hf ? 1 : 0) : invalid;
    if (!invalid_is_collision || max_shadow_px <= 0) continue;
    // Runs of unmeasured pixels that meet the window: obstacles up to their ends' straight line.
    for (int x = window.x; x < window.right(); ++x) {
      if (valid[x]) continue;
      int x0 = x, x1 = x;  // the run [x0, x1], over the whole row
      while (x0 > 0 && !valid[x0 - 1]) --x0;
      while (x1 + 1 < W && !valid[x1 + 1]) ++x1;
      const int last = std::min(x1, window.right() - 1);
      if (x0 > 0 && x1 + 1 < W && x1 - x0 + 1 <= max_shadow_px) {
        const float left = height[x0 - 1], right = height[x1 + 1];
        const float step = (right - left) / static_cast<float>(x1 - x0 + 2);
        for (int u = x; u <= last; ++u) dst[u] = left + step * static_cast<float>(u - x0 + 1) >= hf ? 1 : 0;
      }
      x = last;
    }
  }
}

void gaussian_smooth(const Image<std::uint8_t>& binary, double sigma_px, Image<float>& out) {
  Image<float> rows;
  stages::GaussianSmoother(sigma_px).smooth(binary, rows, out);
}

// =============================================================================================
// The evaluator.

struct GraspabilityEvaluator::Worker {
  explicit Worker(double tie_tolerance) : peaks(tie_tolerance) {}
  std::unique_ptr<kernels::PreparedKernel> contact_kernel, collision_kernel;
  // record_maps with a kernel that does not count: naive counts for the maps.
  std::unique_ptr<kernels::PreparedKernel> contact_counter, collision_counter;
  Image<std::uint8_t> contact_image, collision_image;  // full-size, filled per candidate window
  std::vector<Image<std::uint8_t>> contact, collide;   // decisions per orientation
  Image<std::uint8_t> graspable_binary;
  Image<float> rows, smoothed;          // roi-sized, written only where needed
  stages::PeakSearch peaks;             // reused across candidates
  std::vector<stages::Span> spans;      // per roi row: where f can be read
  std::vector<std::uint8_t> need_row;   // per roi row: the horizontal pass is read there
  std::vector<std::uint8_t> padded_row; // one roi row with zeros either side
};

GraspabilityEvaluator::GraspabilityEvaluator(const GripperModel& gripper, Size image_size,
                                             const GraspabilityConfig& config)
    : gripper_(gripper), size_(image_size), config_(config) {
  validate(config);
  if (image_size.width <= 0 || image_size.height <= 0) throw Error("depth", "image has no pixels");
  if (gripper.orientations() < 1) throw Error("gripper", "model has no orientation");
  sigma_px_ = gaussian_sigma_px(config, gripper);
  smoother_ = stages::GaussianSmoother(sigma_px_);
  collision_thresholds_.assign(gripper.orientations(), 1);
  const kernels::Kernel& kernel = kernels::find_kernel(config.kernel);
  const bool collision = counts_collision(gripper);
  const bool own_counter = config.record_maps && !kernel.computes_counts();
  kernels::KernelOptions options;
  options.threads = config.kernel_threads;
  for (int t = 0; t < config.threads; ++t) {
    auto w = std::make_unique<Worker>(config.tie_tolerance);
    w->contact_kernel = kernel.prepare(gripper.contact, image_size, options);
    if (collision) w->collision_kernel = kernel.prepare(gripper.collision, image_size, options);
    if (own_counter) {
      const kernels::Kernel& naive = kernels::find_kernel("naive");
      w->contact_counter = naive.prepare(gripper.contact, image_size, options);
      if (collision) w->collision_counter = naive.prepare(gripper.collision, image_size, options);
    }
    w->contact_image.reset(image_size.width, image_size.height, 0);
    w->collision_image.reset(image_size.width, image_size.height, 0);
    w->contact.resize(gripper.orientations());
    w->collide.resize(gripper.orientations());
    workers_.push_back(std::move(w));
  }
}

GraspabilityEvaluator::~GraspabilityEvaluator() = default;

// Stage 1: eq. 8-11, the window thresholded, then the decisions for all N orientations at once.
void GraspabilityEvaluator::decide(Worker& w, const HeightMap& map, const CandidateSearch& s) const {
  threshold_contact(map, s.surface_height_mm, s.window, w.contact_image);
  w.contact_kernel->decide(w.contact_image.view(), s.roi, 0, s.contact_threshold, w.contact);
  if (s.counts_collision) {
    threshold_collision(map, s.surface_height_mm - s.depth_below_surface_mm, config_.invalid_is_collision,
                        s.max_shadow_px, s.window, w.collision_image);
    w.collision_kernel->decide(w.collision_image.view(), s.roi, config_.border_is_collision ? 1 : 0,
                               collision_thresholds_, w.collide);
  }
}

// Stages 2-4 for orientation i: combination, smoothing on the spans where f may be non-zero,
// and the peaks of those rows (interleaved row by row, so each smoothed row is read while hot).
void GraspabilityEvaluator::search_orientation(Worker& w, const Segmentation& seg, const CandidateSearch& s, int i,
                                               std::uint8_t* graspable_map) const {
  const int W = s.roi.width, H = s.roi.height;
  const bool vacuum = gripper_.description.target == TargetFunction::vacuum;
  const std::uint8_t* contact = w.contact[i].data();
  const std::uint8_t* collide = s.counts_collision ? w.collide[i].data() : nullptr;
  std::uint8_t* bin = w.graspable_binary.data();
  const Rect nonzero = stages::combine(contact, collide, W, H, bin);
  if (nonzero.empty()) return;
  // G is exactly 0 outside the nonzero box grown by the Gaussian's radius (`written`).
  const int gr = smoother_.radius();
  const Rect written =
      intersect({nonzero.x - gr, nonzero.y - gr, nonzero.width + 2 * gr, nonzero.height + 2 * gr}, {0, 0, W, H});
  auto allowed_row = [&](int y) {
    const std::size_t row = static_cast<std::size_t>(y) * W;
    return stages::AllowedRow{seg.workspace.row(s.roi.y + y) + s.roi.x,
                              vacuum ? contact + row : (collide ? collide + row : nullptr), vacuum};
  };
  // eq. 13-14 read G only where f may be non-zero; per row of `written`, the span of such pixels.
  int cx0 = written.right(), cx1 = written.x - 1;
  bool any_row = false;
  std::fill(w.need_row.begin(), w.need_row.end(), 0);
  for (int y = written.y; y < written.bottom(); ++y) {
    const stages::Span span = stages::allowed_span(allowed_row(y), written.x, written.right());
    w.spans[y] = span;
    if (span.empty()) continue;
    any_row = true;
    cx0 = std::min(cx0, span.begin), cx1 = std::max(cx1, span.end);
    // The horizontal pass is needed on the nonzero rows this output row reads.
    for (int k = std::max(nonzero.y, y - gr); k <= std::min(nonzero.bottom() - 1, y + gr); ++k) w.need_row[k] = 1;
  }
  if (!any_row) return;
  for (int y = nonzero.y; y < nonzero.bottom(); ++y)
    if (w.need_row[y])
      smoother_.horizontal(bin + static_cast<std::size_t>(y) * W, W, cx0, cx1, w.rows.row(y), w.padded_row.data());
  for (int y = written.y; y < written.bottom(); ++y) {
    const stages::Span span = w.spans[y];
    if (span.empty()) continue;
    float* g = w.smoothed.row(y);
    smoother_.vertical(w.rows.data(), static_cast<std::size_t>(W), y, std::max(-gr, nonzero.y - y),
                       std::min(gr, nonzero.bottom() - 1 - y), span.begin, span.end, g);
    w.peaks.scan_row(g, span.begin, span.end, y, i, allowed_row(y),
                     graspable_map ? graspable_map + static_cast<std::size_t>(y) * W : nullptr);
  }
  w.peaks.prune();
}

void GraspabilityEvaluator::record_maps(Worker& w, const CandidateSearch& s, CandidateGrasp& result) const {
  auto maps = std::make_shared<CandidateMaps>();
  const int n = gripper_.orientations();
  maps->window = s.window;
  maps->contact_threshold = s.contact_threshold;
  copy_window(w.contact_image, s.window, maps->contact_region);
  kernels::PreparedKernel& contact_counter = w.contact_counter ? *w.contact_counter : *w.contact_kernel;
  maps->contact_counts.resize(n);
  contact_counter.count(w.contact_image.view(), s.roi, 0, maps->contact_counts);
  if (s.counts_collision) {
    copy_window(w.collision_image, s.window, maps->collision_region);
    kernels::PreparedKernel& collision_counter = w.collision_counter ? *w.collision_counter : *w.collision_kernel;
    maps->collision_counts.resize(n);
    collision_counter.count(w.collision_image.view(), s.roi, config_.border_is_collision ? 1 : 0,
                            maps->collision_counts);
  }
  maps->graspable.resize(n);
  maps->graspability.resize(n);
  for (int i = 0; i < n; ++i) {
    maps->graspable[i].resize(s.roi.width, s.roi.height);
    stages::combine(w.contact[i].data(), s.counts_collision ? w.collide[i].data() : nullptr, s.roi.width,
                    s.roi.height, maps->graspable[i].data());
    smoother_.smooth(maps->graspable[i], w.rows, maps->graspability[i]);
  }
  result.maps = std::move(maps);
}

void GraspabilityEvaluator::evaluate_one(Worker& w, const HeightMap& map, const Segmentation& seg,
                                         const Candidate& c, CandidateGrasp& result) const {
  // Start from a default result, keeping only the graspable map's storage (left empty here).
  {
    Image<std::uint8_t> keep = std::move(result.graspable);
    result = CandidateGrasp{};
    result.graspable = std::move(keep);
    result.graspable.resize(0, 0);
  }
  result.candidate = c.id;
  result.skipped = skip_reason(c, gripper_, config_);
  if (!result.skipped.empty()) return;
  const CandidateSearch s = candidate_search(c, gripper_, size_, config_);
  result.roi = s.roi;
  result.depth_below_surface_mm = s.depth_below_surface_mm;
  decide(w, map, s);

  const Rect& roi = s.roi;
  if (config_.keep_maps) result.graspable.reset(roi.width, roi.height, 0);
  w.graspable_binary.resize(roi.width, roi.height);
  w.smoothed.resize(roi.width, roi.height);
  w.rows.resize(roi.width, roi.height);
  w.spans.resize(roi.height);
  w.need_row.resize(roi.height);
  w.padded_row.resize(static_cast<std::size_t>(roi.width) + 2 * smoother_.radius());
  w.peaks.clear();
  for (int i = 0; i < gripper_.orientations(); ++i)
    search_orientation(w, seg, s, i, config_.keep_maps ? result.graspable.data() : nullptr);
  if (config_.record_maps) record_maps(w, s, result);

  const stages::Peak* chosen = w.peaks.choose(c.centroid, {roi.x, roi.y});
  if (!chosen) return;
  result.found = true;
  result.x = roi.x + chosen->x;
  result.y = roi.y + chosen->y;
  result.orientation = chosen->orientation;
  result.theta = gripper_.thetas[chosen->orientation];
  result.score = chosen->f;
}

std::vector<CandidateGrasp> GraspabilityEvaluator::evaluate(const HeightMap& map, const Segmentation& seg) {
  std::vector<CandidateGrasp> results;
  evaluate(map, seg, results);
  return results;
}

void GraspabilityEvaluator::evaluate(const HeightMap& map, const Segmentation& seg,
                                     std::vector<CandidateGrasp>& results) {
  if (map.height.size() != size_) throw Error("depth", "height map size differs from the prepared size");
  const int count = static_cast<int>(seg.candidates.size());
  results.resize(count);
  // Each worker owns its buffers; results go by candidate index, so the thread count and which
  // worker took which candidate never change them.
  parallel_for(count, static_cast<int>(workers_.size()), [&](int k, int worker) {
    evaluate_one(*workers_[worker], map, seg, seg.candidates[k], results[k]);
  });
}

}  // namespace fge::pipeline
