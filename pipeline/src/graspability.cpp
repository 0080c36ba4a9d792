#include "fge/pipeline/graspability.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/json_keys.h"
#include "fge/kernels/registry.h"

namespace fge::pipeline {
namespace {

std::vector<float> gaussian_weights(double sigma_px) {
  if (sigma_px <= 0) return {1.0f};
  const int r = static_cast<int>(std::ceil(3.0 * sigma_px));
  std::vector<double> w(2 * r + 1);
  double sum = 0;
  for (int k = -r; k <= r; ++k) sum += w[k + r] = std::exp(-0.5 * k * k / (sigma_px * sigma_px));
  std::vector<float> out(w.size());
  for (std::size_t k = 0; k < w.size(); ++k) out[k] = static_cast<float>(w[k] / sum);
  return out;
}

// Separable correlation with zero padding, computed only over `nonzero` (the bounding box of
// the set pixels) grown by the radius: everywhere else the result is exactly 0. The order of
// additions is fixed by the loops (vectorisation only runs them side by side across x), and
// skipped terms are exact zeros, so the result is a pure function of the binary input.
// Returns the rectangle where `out` was written; callers read nothing outside it.
Rect smooth(const Image<std::uint8_t>& binary, Rect nonzero, const std::vector<float>& w, Image<float>& rows,
            Image<float>& out) {
  const int W = binary.width(), H = binary.height();
  const int r = static_cast<int>(w.size() / 2);
  rows.resize(W, H);
  out.resize(W, H);
  const Rect grown = intersect({nonzero.x - r, nonzero.y - r, nonzero.width + 2 * r, nonzero.height + 2 * r}, {0, 0, W, H});
  const int gx0 = grown.x, gx1 = grown.right();
  for (int y = nonzero.y; y < nonzero.bottom(); ++y) {
    const std::uint8_t* b = binary.row(y);
    float* dst = rows.row(y);
    std::fill(dst + gx0, dst + gx1, 0.0f);
    for (int k = -r; k <= r; ++k) {
      const float wk = w[k + r];
      const int x0 = std::max(gx0, -k), x1 = std::min(gx1, W - k);
      for (int x = x0; x < x1; ++x) dst[x] += wk * static_cast<float>(b[x + k]);
    }
  }
  for (int y = grown.y; y < grown.bottom(); ++y) {
    float* dst = out.row(y);
    std::fill(dst + gx0, dst + gx1, 0.0f);
    const int k0 = std::max(-r, nonzero.y - y), k1 = std::min(r, nonzero.bottom() - 1 - y);
    for (int k = k0; k <= k1; ++k) {
      const float wk = w[k + r];
      const float* src = rows.row(y + k);
      for (int x = gx0; x < gx1; ++x) dst[x] += wk * src[x];
    }
  }
  return grown;
}

}  // namespace

void validate(const GraspabilityConfig& c) {
  if (c.orientations < 1) throw Error("--orientations", "N must be at least 1, got " + std::to_string(c.orientations));
  if (c.orientations > 720) throw Error("--orientations", "N must be at most 720");
  if (c.threads < 1 || c.threads > 256) throw Error("--threads", "must be between 1 and 256");
  if (c.kernel_threads < 1 || c.kernel_threads > 256) throw Error("--kernel-threads", "must be between 1 and 256");
  if (!(c.gaussian_sigma_px >= 0) || c.gaussian_sigma_px > 100)
    throw Error("--sigma", "Gaussian sigma must lie in [0, 100] pixels");
  if (!(c.tie_tolerance >= 0)) throw Error("graspability.tie_tolerance", "must be non-negative");
  if (!(c.vacuum_max_plane_rms_mm >= 0) || !(c.vacuum_max_tilt_deg >= 0))
    throw Error("graspability.vacuum_*", "limits must be non-negative");
  kernels::find_kernel(c.kernel);
}

nlohmann::json to_json(const GraspabilityConfig& c) {
  return {{"orientations", c.orientations},
          {"kernel", c.kernel},
          {"kernel_threads", c.kernel_threads},
          {"threads", c.threads},
          {"gaussian_sigma_px", c.gaussian_sigma_px},
          {"invalid_is_collision", c.invalid_is_collision},
          {"border_is_collision", c.border_is_collision},
          {"floor_clearance_mm", c.floor_clearance_mm},
          {"tie_tolerance", c.tie_tolerance},
          {"vacuum_max_plane_rms_mm", c.vacuum_max_plane_rms_mm},
          {"vacuum_max_tilt_deg", c.vacuum_max_tilt_deg}};
}

void from_json(const nlohmann::json& j, GraspabilityConfig& c, const std::string& source) {
  require_known_keys(j, {"orientations", "kernel", "kernel_threads", "threads", "gaussian_sigma_px",
                         "invalid_is_collision", "border_is_collision", "floor_clearance_mm", "tie_tolerance",
                         "vacuum_max_plane_rms_mm", "vacuum_max_tilt_deg"},
                     source, "graspability");
  try {
    c.orientations = j.value("orientations", c.orientations);
    c.kernel = j.value("kernel", c.kernel);
    c.kernel_threads = j.value("kernel_threads", c.kernel_threads);
    c.threads = j.value("threads", c.threads);
    c.gaussian_sigma_px = j.value("gaussian_sigma_px", c.gaussian_sigma_px);
    c.invalid_is_collision = j.value("invalid_is_collision", c.invalid_is_collision);
    c.border_is_collision = j.value("border_is_collision", c.border_is_collision);
    c.floor_clearance_mm = j.value("floor_clearance_mm", c.floor_clearance_mm);
    c.tie_tolerance = j.value("tie_tolerance", c.tie_tolerance);
    c.vacuum_max_plane_rms_mm = j.value("vacuum_max_plane_rms_mm", c.vacuum_max_plane_rms_mm);
    c.vacuum_max_tilt_deg = j.value("vacuum_max_tilt_deg", c.vacuum_max_tilt_deg);
  } catch (const nlohmann::json::exception& e) {
    throw Error(source, std::string("graspability section: ") + e.what());
  }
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

void threshold_collision(const HeightMap& map, double h_minus_d, bool invalid_is_collision, Rect window,
                         Image<std::uint8_t>& collision) {
  const float hf = static_cast<float>(h_minus_d);
  const std::uint8_t invalid = invalid_is_collision ? 1 : 0;
  for (int y = window.y; y < window.bottom(); ++y) {
    const float* height = map.height.row(y);
    const std::uint8_t* valid = map.valid.row(y);
    std::uint8_t* dst = collision.row(y);
    for (int x = window.x; x < window.right(); ++x) dst[x] = valid[x] ? (height[x] >= hf ? 1 : 0) : invalid;
  }
}

void gaussian_smooth(const Image<std::uint8_t>& binary, double sigma_px, Image<float>& out) {
  Image<float> rows;
  out.reset(binary.width(), binary.height(), 0.0f);
  int x0 = binary.width(), y0 = binary.height(), x1 = -1, y1 = -1;
  for (int y = 0; y < binary.height(); ++y)
    for (int x = 0; x < binary.width(); ++x)
      if (binary(x, y)) {
        x0 = std::min(x0, x), x1 = std::max(x1, x);
        y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
  if (x1 < 0) return;
  smooth(binary, {x0, y0, x1 - x0 + 1, y1 - y0 + 1}, gaussian_weights(sigma_px), rows, out);
}

struct GraspabilityEvaluator::Worker {
  struct Peak {
    int x, y, i;
    double f;
  };
  std::unique_ptr<kernels::PreparedKernel> contact_kernel;
  std::unique_ptr<kernels::PreparedKernel> collision_kernel;
  Image<std::uint8_t> contact_image, collision_image;  // full-size, filled per candidate window
  std::vector<Image<std::uint8_t>> contact, collide;   // decisions per orientation
  Image<std::uint8_t> graspable_binary;
  Image<float> rows, smoothed;          // roi-sized, written only where needed
  std::vector<Peak> peaks;              // reused across candidates
  std::vector<int> span_x0, span_x1;    // per roi row: where f can be read
  std::vector<std::uint8_t> need_row;   // per roi row: the horizontal pass is read there
  std::vector<std::uint8_t> padded_row; // one roi row with zeros either side
};

GraspabilityEvaluator::GraspabilityEvaluator(const GripperModel& gripper, Size image_size,
                                             const GraspabilityConfig& config)
    : gripper_(gripper), size_(image_size), config_(config) {
  validate(config);
  if (image_size.width <= 0 || image_size.height <= 0) throw Error("depth", "image has no pixels");
  if (gripper.orientations() < 1) throw Error("gripper", "model has no orientation");
  const kernels::Kernel& kernel = kernels::find_kernel(config.kernel);
  gaussian_weights_ = gaussian_weights(config.gaussian_sigma_px);
  // Sums of every pattern of taps, each added in tap order from 0.0f (the horizontal pass's
  // order), when the table is small (up to 2^13 floats: sigma up to 2 px).
  if (gaussian_weights_.size() <= 13) {
    const std::size_t taps = gaussian_weights_.size();
    pattern_sums_.assign(std::size_t{1} << taps, 0.0f);
    for (std::size_t p = 0; p < pattern_sums_.size(); ++p) {
      float sum = 0.0f;
      for (std::size_t j = 0; j < taps; ++j) sum += gaussian_weights_[j] * static_cast<float>((p >> j) & 1);
      pattern_sums_[p] = sum;
    }
  }
  kernels::KernelOptions options;
  options.threads = config.kernel_threads;
  for (int t = 0; t < config.threads; ++t) {
    auto w = std::make_unique<Worker>();
    w->contact_kernel = kernel.prepare(gripper.contact, image_size, options);
    if (gripper.has_collision()) w->collision_kernel = kernel.prepare(gripper.collision, image_size, options);
    w->contact_image.reset(image_size.width, image_size.height, 0);
    w->collision_image.reset(image_size.width, image_size.height, 0);
    w->contact.resize(gripper.orientations());
    w->collide.resize(gripper.orientations());
    workers_.push_back(std::move(w));
  }
}

GraspabilityEvaluator::~GraspabilityEvaluator() = default;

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
  const GripperDescription& g = gripper_.description;
  const bool vacuum = g.target == TargetFunction::vacuum;
  if (vacuum) {
    if (config_.vacuum_max_plane_rms_mm > 0 && c.plane_rms_mm > config_.vacuum_max_plane_rms_mm) {
      result.skipped = "not flat enough for a pad: plane RMS " + std::to_string(c.plane_rms_mm) + " mm";
      return;
    }
    if (config_.vacuum_max_tilt_deg > 0 && c.tilt_deg > config_.vacuum_max_tilt_deg) {
      result.skipped = "face tilted " + std::to_string(c.tilt_deg) + " degrees";
      return;
    }
  }
  const Rect image{0, 0, size_.width, size_.height};
  const int r = gripper_.radius_px();
  const Rect roi = intersect({c.bounds.x - r, c.bounds.y - r, c.bounds.width + 2 * r, c.bounds.height + 2 * r}, image);
  const Rect window = intersect({roi.x - r, roi.y - r, roi.width + 2 * r, roi.height + 2 * r}, image);
  result.roi = roi;

  // eq. 8-11: threshold the window, then count (as decisions) for all N orientations at once.
  const double h = c.surface_height_mm;
  double d = g.depth_mm;
  if (config_.floor_clearance_mm >= 0) d = std::clamp(h - config_.floor_clearance_mm, 0.0, d);
  result.depth_below_surface_mm = d;
  threshold_contact(map, h, window, w.contact_image);
  w.contact_kernel->decide(w.contact_image.view(), roi, 0, gripper_.contact_threshold, w.contact);
  if (gripper_.has_collision() && !vacuum) {
    threshold_collision(map, h - d, config_.invalid_is_collision, window, w.collision_image);
    const std::vector<std::int32_t> one(gripper_.orientations(), 1);
    w.collision_kernel->decide(w.collision_image.view(), roi, config_.border_is_collision ? 1 : 0, one, w.collide);
  }

  if (config_.keep_maps) result.graspable.reset(roi.width, roi.height, 0);
  w.graspable_binary.resize(roi.width, roi.height);
  w.smoothed.resize(roi.width, roi.height);
  w.rows.resize(roi.width, roi.height);
  double best = 0.0;
  using Peak = Worker::Peak;
  std::vector<Peak>& peaks = w.peaks;
  peaks.clear();
  const double tol = config_.tie_tolerance;
  const std::vector<float>& wt = gaussian_weights_;
  const int gr = static_cast<int>(wt.size() / 2);
  const bool use_collide = gripper_.has_collision() && !vacuum;
  w.span_x0.resize(roi.height);
  w.span_x1.resize(roi.height);
  w.need_row.resize(roi.height);
  w.padded_row.resize(static_cast<std::size_t>(roi.width) + 2 * gr);
  for (int i = 0; i < gripper_.orientations(); ++i) {
    // eq. 12: G_i = g * (T_i >= t AND NOT C_i >= 1) (multi-finger), g * (T_i >= S_t) (vacuum).
    const std::uint8_t* contact = w.contact[i].data();
    const std::uint8_t* collide = use_collide ? w.collide[i].data() : nullptr;
    std::uint8_t* bin = w.graspable_binary.data();
    int bx0 = roi.width, bx1 = -1, by0 = roi.height, by1 = -1;
    for (int y = 0; y < roi.height; ++y) {
      std::uint8_t any = 0;
      const std::size_t row = static_cast<std::size_t>(y) * roi.width;
      std::uint8_t* b = bin + row;
      const std::uint8_t* ct = contact + row;
      if (collide) {
        const std::uint8_t* cl = collide + row;
        for (int x = 0; x < roi.width; ++x) any |= b[x] = ct[x] & (cl[x] ^ 1);
      } else {
        for (int x = 0; x < roi.width; ++x) any |= b[x] = ct[x];
      }
      if (!any) continue;
      by0 = std::min(by0, y), by1 = y;
      int first = 0, last = roi.width - 1;
      while (!b[first]) ++first;
      while (!b[last]) --last;
      bx0 = std::min(bx0, first), bx1 = std::max(bx1, last);
    }
    if (by1 < 0) continue;
    // G is exactly 0 outside the nonzero box grown by the Gaussian's radius (`written`).
    const Rect nonzero{bx0, by0, bx1 - bx0 + 1, by1 - by0 + 1};
    const Rect written = intersect({bx0 - gr, by0 - gr, nonzero.width + 2 * gr, nonzero.height + 2 * gr},
                                   {0, 0, roi.width, roi.height});
    // eq. 13-14 read G only where f may be non-zero: where the gripper is allowed (C == 0, or the
    // pad full) inside the workspace. Per row of `written`, the span of such pixels; G is computed
    // on those spans only, each value by the same sums in the same order as a full smoothing.
    int cx0 = written.right(), cx1 = written.x - 1;
    bool any_row = false;
    std::fill(w.need_row.begin(), w.need_row.end(), 0);
    for (int y = written.y; y < written.bottom(); ++y) {
      const std::uint8_t* ws = seg.workspace.row(roi.y + y) + roi.x;
      const std::size_t row = static_cast<std::size_t>(y) * roi.width;
      const std::uint8_t* al = vacuum ? contact + row : (collide ? collide + row : nullptr);
      int a = written.x, e = written.right() - 1;
      if (vacuum) {
        while (a <= e && !(al[a] && ws[a])) ++a;
        while (e >= a && !(al[e] && ws[e])) --e;
      } else if (al) {
        while (a <= e && (al[a] || !ws[a])) ++a;
        while (e >= a && (al[e] || !ws[e])) --e;
      } else {
        while (a <= e && !ws[a]) ++a;
        while (e >= a && !ws[e]) --e;
      }
      w.span_x0[y] = a;
      w.span_x1[y] = e + 1;
      if (a > e) continue;
      any_row = true;
      cx0 = std::min(cx0, a), cx1 = std::max(cx1, e + 1);
      // The horizontal pass is needed on the nonzero rows this output row reads.
      for (int k = std::max(nonzero.y, y - gr); k <= std::min(nonzero.bottom() - 1, y + gr); ++k) w.need_row[k] = 1;
    }
    if (!any_row) continue;
    // Horizontal pass (zero padding: terms outside the image are exact zeros and skipped).
    // With few taps, a table of every tap pattern's sum (added in tap order from 0, as the loop
    // below adds them; a term of a 0 pixel is an exact +0 and changes nothing) gives each value.
    const bool by_table = !pattern_sums_.empty();
    for (int y = nonzero.y; y < nonzero.bottom(); ++y) {
      if (!w.need_row[y]) continue;
      const std::uint8_t* b = bin + static_cast<std::size_t>(y) * roi.width;
      float* dst = w.rows.row(y);
      if (by_table) {
        // The row with gr zeros either side, so every window reads inside it.
        std::uint8_t* padded = w.padded_row.data();
        std::fill(padded, padded + gr, 0);
        std::copy(b, b + roi.width, padded + gr);
        std::fill(padded + gr + roi.width, padded + 2 * gr + roi.width, 0);
        // Bit j of p = pixel x - gr + j, i.e. padded[x + j].
        std::uint32_t p = 0;
        for (int j = 0; j < 2 * gr; ++j) p |= static_cast<std::uint32_t>(padded[cx0 + j]) << j;
        const float* sums = pattern_sums_.data();
        for (int x = cx0; x < cx1; ++x) {
          p |= static_cast<std::uint32_t>(padded[x + 2 * gr]) << (2 * gr);
          dst[x] = sums[p];
          p >>= 1;
        }
        continue;
      }
      std::fill(dst + cx0, dst + cx1, 0.0f);
      for (int k = -gr; k <= gr; ++k) {
        const float wk = wt[k + gr];
        const int x0 = std::max(cx0, -k), x1 = std::min(cx1, roi.width - k);
        for (int x = x0; x < x1; ++x) dst[x] += wk * static_cast<float>(b[x + k]);
      }
    }
    for (int y = written.y; y < written.bottom(); ++y) {
      const int a = w.span_x0[y], e = w.span_x1[y];
      if (a >= e) continue;
      // Vertical pass on this row's span: each value from 0.0f, terms added in k order, kept in
      // registers over 8-pixel blocks (the same operations as accumulating row by row in memory).
      float* s = w.smoothed.row(y);
      const int k0 = std::max(-gr, nonzero.y - y), k1 = std::min(gr, nonzero.bottom() - 1 - y);
      const float* rows0 = w.rows.data();
      const std::size_t stride = static_cast<std::size_t>(roi.width);
      int xb = a;
      for (; xb + 8 <= e; xb += 8) {
        float acc[8] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
        for (int k = k0; k <= k1; ++k) {
          const float wk = wt[k + gr];
          const float* src = rows0 + static_cast<std::size_t>(y + k) * stride + xb;
          for (int j = 0; j < 8; ++j) acc[j] += wk * src[j];
        }
        for (int j = 0; j < 8; ++j) s[xb + j] = acc[j];
      }
      for (; xb < e; ++xb) {
        float acc = 0.0f;
        for (int k = k0; k <= k1; ++k) acc += wt[k + gr] * rows0[static_cast<std::size_t>(y + k) * stride + xb];
        s[xb] = acc;
      }
      // eq. 13-14: f = G where C == 0 (multi-finger) or where the pad is full (vacuum), in the
      // workspace. A row whose largest f lies below best - tol can add no peak.
      const std::uint8_t* ws = seg.workspace.row(roi.y + y) + roi.x;
      const std::size_t row = static_cast<std::size_t>(y) * roi.width;
      const std::uint8_t* ct = contact + row;
      const std::uint8_t* cl = collide ? collide + row : nullptr;
      auto allowed = [&](int x) { return (vacuum ? ct[x] != 0 : !(cl && cl[x])) && ws[x]; };
      float row_max = 0.0f;
      for (int x = a; x < e; ++x) row_max = std::max(row_max, allowed(x) ? s[x] : 0.0f);
      if (row_max <= 0.0f) continue;
      if (config_.keep_maps) {
        std::uint8_t* gm = result.graspable.data() + row;
        for (int x = a; x < e; ++x) gm[x] |= (allowed(x) && s[x] > 0.0f) ? 1 : 0;
      }
      if (static_cast<double>(row_max) < best - tol) continue;
      for (int x = a; x < e; ++x) {
        if (!allowed(x)) continue;
        const double f = s[x];
        if (f <= 0.0) continue;
        if (f < best - tol) continue;
        if (f > best) best = f;
        peaks.push_back({x, y, i, f});
      }
    }
    // Forget the candidates the maximum has left behind, so the list stays short.
    std::erase_if(peaks, [&](const Peak& p) { return p.f < best - tol; });
  }
  std::erase_if(peaks, [&](const Peak& p) { return p.f < best - tol; });
  if (peaks.empty()) return;
  // Tie rule: the peak nearest the segment's centroid; then the lower orientation, then raster order.
  const Peak* chosen = nullptr;
  double chosen_d2 = 0;
  for (const Peak& p : peaks) {
    const double dx = roi.x + p.x - c.centroid.x(), dy = roi.y + p.y - c.centroid.y();
    const double d2 = dx * dx + dy * dy;
    if (!chosen || d2 < chosen_d2) {
      chosen = &p;
      chosen_d2 = d2;
    }
  }
  result.found = true;
  result.x = roi.x + chosen->x;
  result.y = roi.y + chosen->y;
  result.orientation = chosen->i;
  result.theta = gripper_.thetas[chosen->i];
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
  results.resize(seg.candidates.size());
  const int T = std::min<int>(static_cast<int>(workers_.size()), std::max<int>(1, static_cast<int>(seg.candidates.size())));
  auto run = [&](int t) {
    for (std::size_t k = t; k < seg.candidates.size(); k += T)
      evaluate_one(*workers_[t], map, seg, seg.candidates[k], results[k]);
  };
  if (T == 1) {
    run(0);
  } else {
    std::vector<std::thread> threads;
    for (int t = 1; t < T; ++t) threads.emplace_back(run, t);
    run(0);
    for (auto& th : threads) th.join();
  }
}

}  // namespace fge::pipeline
