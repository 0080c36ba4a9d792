#include "fge/pipeline/noise.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <span>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/core/stats.h"

namespace fge::pipeline {
namespace {

inline bool measured(float z) { return std::isfinite(z) && z > 0.0f; }

// One patch with its top-left pixel at (x0, y0), or false when a pixel has no measurement.
// Least squares in centred offsets u, v (sum u = sum v = sum u v = 0), values relative to the
// first one (depths of hundreds of mm, residuals of tenths: double and a local origin keep the
// residual sum of squares exact enough).
bool fit_patch(const Image<float>& depth, int x0, int y0, int n, const CameraIntrinsics& camera, double suu,
               SurfacePatch& patch, std::vector<float>& differences) {
  const float origin = depth(x0, y0);
  double s = 0, su = 0, sv = 0, ss = 0;
  const double half = 0.5 * (n - 1);
  for (int j = 0; j < n; ++j) {
    const float* row = depth.row(y0 + j) + x0;
    const double v = j - half;
    for (int i = 0; i < n; ++i) {
      if (!measured(row[i])) return false;
      const double z = static_cast<double>(row[i]) - origin;
      s += z;
      su += (i - half) * z;
      sv += v * z;
      ss += z * z;
    }
  }
  // Neighbour differences along the first row, for the quantisation step.
  const float* first = depth.row(y0) + x0;
  for (int i = 0; i + 1 < n; ++i) {
    const float d = std::fabs(first[i + 1] - first[i]);
    if (d > 0.0f) differences.push_back(d);
  }
  const double count = static_cast<double>(n) * n;
  const double mean = s / count;
  const double sxx = n * suu;  // sum of u^2 over the patch (= sum of v^2)
  const double b = su / sxx, c = sv / sxx;
  const double rss = std::max(0.0, ss - count * mean * mean - b * b * sxx - c * c * sxx);
  const double z = origin + mean;
  const double px = x0 + half, py = y0 + half;
  // The surface P(x, y) = z(x, y) r(x, y), r = ((x - cx) / fx, (y - cy) / fy, 1); its normal is
  // dP/dx x dP/dy with dP/dx = z_x r + z (1/fx, 0, 0) and dP/dy = z_y r + z (0, 1/fy, 0).
  const Eigen::Vector3d r((px - camera.cx) / camera.fx, (py - camera.cy) / camera.fy, 1.0);
  const Eigen::Vector3d dx = b * r + Eigen::Vector3d(z / camera.fx, 0, 0);
  const Eigen::Vector3d dy = c * r + Eigen::Vector3d(0, z / camera.fy, 0);
  Eigen::Vector3d normal = dx.cross(dy);
  const double length = normal.norm();
  if (!(length > 0) || !std::isfinite(length)) return false;
  normal /= length;
  if (normal.dot(r) > 0) normal = -normal;  // face the camera
  patch.x = static_cast<float>(px);
  patch.y = static_cast<float>(py);
  patch.depth_mm = static_cast<float>(z);
  patch.sigma_mm = static_cast<float>(std::sqrt(rss / (count - 3)));
  patch.cos_incidence = static_cast<float>(-normal.dot(r) / r.norm());
  patch.point = (z * r).cast<float>();
  patch.normal = normal.cast<float>();
  return true;
}

// The quantisation step: the 1st percentile of the positive neighbour differences, accepted when
// at least 90 % of them lie within a tenth of a step of a whole multiple of it; refined to the mean
// of the differences of one step.
double quantisation_step(std::vector<float>& differences) {
  if (differences.size() < 20) return 0.0;
  const double q = quantile_in_place(std::span<float>(differences), 0.01);
  if (!(q > 0)) return 0.0;
  std::size_t on_grid = 0, one_step = 0;
  double one_step_sum = 0;
  for (float d : differences) {
    const double k = d / q;
    if (std::fabs(k - std::round(k)) <= 0.1) ++on_grid;
    if (std::fabs(k - 1.0) <= 0.1) {
      ++one_step;
      one_step_sum += d;
    }
  }
  if (on_grid < 0.9 * differences.size() || one_step == 0) return 0.0;
  return one_step_sum / one_step;
}

// Every fully measured patch of the grid, and the positive neighbour differences along their first rows.
void sample_patches(const Image<float>& depth_mm, const CameraIntrinsics& camera, const NoiseConfig& config,
                    std::vector<SurfacePatch>& patches, std::vector<float>& differences) {
  patches.clear();
  differences.clear();
  const int n = config.patch_px;
  double suu = 0;
  for (int i = 0; i < n; ++i) suu += (i - 0.5 * (n - 1)) * (i - 0.5 * (n - 1));
  SurfacePatch patch;
  for (int y = 0; y + n <= depth_mm.height(); y += config.stride_px)
    for (int x = 0; x + n <= depth_mm.width(); x += config.stride_px)
      if (fit_patch(depth_mm, x, y, n, camera, suu, patch, differences)) patches.push_back(patch);
}

}  // namespace

double auto_edge_threshold_mm(double sigma_mm, double step_mm) {
  return std::max({2.0, 2.0 * std::numbers::sqrt2 * sigma_mm, 3.0 * step_mm});
}

double auto_plane_rms_tolerance_mm(double sigma_mm) { return std::hypot(0.5, 2.0 * sigma_mm); }

double auto_vacuum_flatness_mm(double sigma_mm) { return std::hypot(0.5, 2.0 * sigma_mm); }

void read_auto(json::ObjectReader& r, std::string_view key, AutoMm& out) {
  const json::Json* v = r.find(key);
  if (!v) return;
  if (v->is_string() && v->get_ref<const std::string&>() == "auto") {
    out.reset();
    return;
  }
  if (!v->is_number()) throw Error(r.where(key), "must be \"auto\" or a number");
  out = json::to_number(*v, r.source(), r.path(key));
}

nlohmann::json auto_to_json(const AutoMm& v) { return v ? nlohmann::json(*v) : nlohmann::json("auto"); }

AutoMm parse_auto(const std::string& text, const std::string& flag) {
  if (text == "auto") return std::nullopt;
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(value))
    throw Error(flag + " " + text, "expected \"auto\" or a number");
  return value;
}

double chi_square_median(int dof) {
  const double k = dof;
  const double t = 1.0 - 2.0 / (9.0 * k);
  return k * t * t * t;
}

void validate(const NoiseConfig& c) {
  if (c.patch_px < 3 || c.patch_px > 32) throw Error("noise.patch_px", "must lie in [3, 32] pixels");
  if (c.stride_px < 1 || c.stride_px > 256) throw Error("noise.stride_px", "must lie in [1, 256] pixels");
  if (!(c.max_incidence_deg > 0 && c.max_incidence_deg <= 90))
    throw Error("noise.max_incidence_deg", "must lie in (0, 90] degrees");
  if (c.min_patches < 1) throw Error("noise.min_patches", "must be at least 1");
  if (c.patches_per_bin < 1) throw Error("noise.patches_per_bin", "must be at least 1");
  if (c.max_bins < 1 || c.max_bins > 64) throw Error("noise.max_bins", "must lie in [1, 64]");
}

nlohmann::json to_json(const NoiseConfig& c) {
  return {{"patch_px", c.patch_px},
          {"stride_px", c.stride_px},
          {"max_incidence_deg", c.max_incidence_deg},
          {"min_patches", c.min_patches},
          {"patches_per_bin", c.patches_per_bin},
          {"max_bins", c.max_bins}};
}

void from_json(const nlohmann::json& j, NoiseConfig& c, const std::string& source) {
  json::ObjectReader r(j, source, "noise");
  r.read("patch_px", c.patch_px)
      .read("stride_px", c.stride_px)
      .read("max_incidence_deg", c.max_incidence_deg)
      .read("min_patches", c.min_patches)
      .read("patches_per_bin", c.patches_per_bin)
      .read("max_bins", c.max_bins);
  r.finish();
}

double NoiseEstimate::sigma_at(double depth_mm) const {
  if (!valid || bins.empty()) return 0.0;
  double sigma = bins.front().sigma_mm;
  if (depth_mm >= bins.back().depth_mm) {
    sigma = bins.back().sigma_mm;
  } else if (depth_mm > bins.front().depth_mm) {
    for (std::size_t k = 1; k < bins.size(); ++k) {
      if (depth_mm > bins[k].depth_mm) continue;
      const NoiseBin &a = bins[k - 1], &b = bins[k];
      const double span = b.depth_mm - a.depth_mm;
      sigma = span > 0 ? a.sigma_mm + (b.sigma_mm - a.sigma_mm) * (depth_mm - a.depth_mm) / span : b.sigma_mm;
      break;
    }
  }
  return std::max(sigma, quantisation_step_mm / std::sqrt(12.0));
}

nlohmann::json to_json(const NoiseEstimate& e) {
  nlohmann::json bins = nlohmann::json::array();
  for (const NoiseBin& b : e.bins) bins.push_back({{"depth_mm", b.depth_mm}, {"sigma_mm", b.sigma_mm}, {"patches", b.patches}});
  return {{"valid", e.valid},
          {"message", e.message},
          {"quantisation_step_mm", e.quantisation_step_mm},
          {"patches_sampled", e.patches_sampled},
          {"patches_used", e.patches_used},
          {"bins", bins}};
}

NoiseEstimate estimate_noise(const Image<float>& depth_mm, const CameraIntrinsics& camera, const NoiseConfig& config) {
  NoiseEstimate e;
  NoiseScratch scratch;
  estimate_noise(depth_mm, camera, config, e, scratch);
  return e;
}

void estimate_noise(const Image<float>& depth_mm, const CameraIntrinsics& camera, const NoiseConfig& config,
                    NoiseEstimate& e, NoiseScratch& scratch) {
  validate(config);
  e = NoiseEstimate{};
  std::vector<SurfacePatch>& patches = scratch.patches;
  std::vector<float>& differences = scratch.differences;
  sample_patches(depth_mm, camera, config, patches, differences);
  const int n = config.patch_px;
  e.patches_sampled = static_cast<int>(patches.size());
  e.quantisation_step_mm = quantisation_step(differences);

  // Patches facing the sensor, in increasing depth, cut into bins of about equal counts.
  const float min_cos = static_cast<float>(std::cos(config.max_incidence_deg * std::numbers::pi / 180.0));
  std::vector<int>& order = scratch.order;
  order.clear();
  for (int k = 0; k < static_cast<int>(patches.size()); ++k)
    if (patches[k].cos_incidence >= min_cos) order.push_back(k);
  e.patches_used = static_cast<int>(order.size());
  if (e.patches_used < config.min_patches) {
    e.message = "only " + std::to_string(e.patches_used) + " fully measured " + std::to_string(n) + "x" +
                std::to_string(n) + " patches facing the sensor (of " + std::to_string(e.patches_sampled) +
                " sampled); at least " + std::to_string(config.min_patches) + " are needed to estimate the noise";
    return;
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return patches[a].depth_mm < patches[b].depth_mm; });
  const int bin_count = std::clamp(e.patches_used / config.patches_per_bin, 1, config.max_bins);
  const int dof = n * n - 3;
  const double consistency = dof / chi_square_median(dof);
  std::vector<float>& variances = scratch.variances;
  for (int b = 0; b < bin_count; ++b) {
    const std::size_t begin = order.size() * b / bin_count, end = order.size() * (b + 1) / bin_count;
    variances.clear();
    for (std::size_t k = begin; k < end; ++k) variances.push_back(patches[order[k]].depth_mm);
    NoiseBin bin;
    bin.depth_mm = median_in_place(std::span<float>(variances));
    variances.clear();
    for (std::size_t k = begin; k < end; ++k) {
      const float s = patches[order[k]].sigma_mm;
      variances.push_back(s * s);
    }
    bin.sigma_mm = std::sqrt(median_in_place(std::span<float>(variances)) * consistency);
    bin.patches = static_cast<int>(end - begin);
    e.bins.push_back(bin);
  }
  e.valid = true;
}

}  // namespace fge::pipeline
