#include "fge/pipeline/height_map.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/core/stats.h"

namespace fge::pipeline {
namespace {

std::vector<float> valid_depths(const Image<float>& depth_mm) {
  std::vector<float> v;
  v.reserve(depth_mm.pixels().size());
  for (float d : depth_mm.pixels())
    if (std::isfinite(d) && d > 0.0f) v.push_back(d);
  return v;
}

// Positive and finite (what a measurement is), tested on the bits: exactly the floats whose
// pattern lies in [1, 0x7f7fffff] (not +-0, negatives, infinities or NaN). Vectorises.
inline bool positive_finite_bits(std::uint32_t u) { return u - 1u < 0x7f7fffffu; }

// Counts the first radix level (high 16 bits) of the positive finite depths into `high`, the
// others into an extra bin that is never selected; returns how many are valid.
std::size_t count_high(std::span<const float> depth, std::vector<std::uint32_t>& high) {
  high.assign((1 << 16) + 1, 0);
  for (float z : depth) {
    std::uint32_t u;
    std::memcpy(&u, &z, 4);
    ++high[positive_finite_bits(u) ? u >> 16 : (1u << 16)];
  }
  return depth.size() - high[1 << 16];
}

std::uint32_t float_bits(float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  return u;
}

// The k-th smallest of the positive finite floats among `values`, exactly, by a two-level radix
// select on their bit patterns (which order like the values), given the first level's histogram
// `high` (count_high); values that are not positive finite are skipped. The low histogram of the last first-level bin is kept in `count` (bin `*count_bin`): selections that
// fall into the same bin (the floor's median and percentile, typically) reuse it.
float kth_smallest_given_high(std::span<const float> values, std::size_t k, const std::vector<std::uint32_t>& high,
                              std::vector<std::uint32_t>& count, std::int64_t* count_bin) {
  std::uint32_t h = 0;
  for (std::size_t seen = 0;; ++h) {
    if (seen + high[h] > k) {
      k -= seen;
      break;
    }
    seen += high[h];
  }
  if (*count_bin != static_cast<std::int64_t>(h)) {
    count.assign(1 << 16, 0);
    for (float v : values) {
      // Values that are no measurement never match a bin (valid bins are below 0x7f80).
      const std::uint32_t u = positive_finite_bits(float_bits(v)) ? float_bits(v) : 0xffffffffu;
      if ((u >> 16) == h) ++count[u & 0xffff];
    }
    *count_bin = h;
  }
  std::uint32_t l = 0;
  for (std::size_t seen = 0;; ++l) {
    if (seen + count[l] > k) break;
    seen += count[l];
  }
  const std::uint32_t u = (h << 16) | l;
  float v;
  std::memcpy(&v, &u, 4);
  return v;
}

// The smallest float t with (double)t >= x, so that for any float z, z < x exactly when z < t.
float float_ceiling(double x) {
  float t = static_cast<float>(x);
  if (static_cast<double>(t) < x) return std::nextafter(t, std::numeric_limits<float>::infinity());
  const float below = std::nextafter(t, -std::numeric_limits<float>::infinity());
  return static_cast<double>(below) >= x ? below : t;
}

// The largest float t with (double)t <= x, so that for any float z, z <= x exactly when z <= t.
float float_floor(double x) {
  float t = static_cast<float>(x);
  if (static_cast<double>(t) > x) return std::nextafter(t, -std::numeric_limits<float>::infinity());
  const float above = std::nextafter(t, std::numeric_limits<float>::infinity());
  return static_cast<double>(above) <= x ? above : t;
}


}  // namespace

nlohmann::json to_json(const HeightMapConfig& c) {
  return {{"background", c.background_path},
          {"reference_depth_mm", c.reference_depth_mm},
          {"reference_percentile", c.reference_percentile},
          {"reference_band_mm", c.reference_band_mm}};
}

void from_json(const nlohmann::json& j, HeightMapConfig& c, const std::string& source) {
  json::ObjectReader r(j, source, "height_map");
  r.read("reference_depth_mm", c.reference_depth_mm)
      .read("reference_percentile", c.reference_percentile)
      .read("reference_band_mm", c.reference_band_mm)
      .read("background", c.background_path);
  r.finish();
}

double median_valid_depth(const Image<float>& depth_mm) {
  std::vector<float> v = valid_depths(depth_mm);
  if (v.empty()) throw Error("depth", "no valid pixel");
  return median_in_place(std::span<float>(v));
}

HeightMap make_height_map(const Image<float>& depth_mm, const HeightMapConfig& config) {
  HeightMap map;
  HeightMapScratch scratch;
  make_height_map(depth_mm, config, map, scratch);
  return map;
}

void make_height_map(const Image<float>& depth_mm, const HeightMapConfig& config, HeightMap& map,
                     HeightMapScratch& scratch) {
  if (!std::isfinite(config.reference_depth_mm) || config.reference_depth_mm < 0)
    throw Error("--reference-depth", "must be a positive depth in mm (or 0 to estimate it)");
  if (!(config.reference_percentile >= 0 && config.reference_percentile <= 100))
    throw Error("--reference-percentile", "must lie in [0, 100]");
  // The order statistics select straight from the image (no compacted copy: in a one-shot call
  // that copy's fresh pages cost more than the selection), skipping what is no measurement.
  std::vector<std::uint32_t>& high = scratch.histogram;
  const std::span<const float> depth(depth_mm.data(), depth_mm.pixels().size());
  const std::size_t count = count_high(depth, high);
  if (count == 0) throw Error("depth", "no valid pixel: every depth value is 0, NaN or negative");
  if (!(config.reference_band_mm >= 0) || !std::isfinite(config.reference_band_mm))
    throw Error("height_map.reference_band_mm", "must be a non-negative number of mm");
  // All order statistics select from the same (valid) values: the first radix level is counted
  // once, and the band's median combines overall ranks just past the values below the band (the
  // band is a contiguous range of the sorted values), which equals the median of its copy. Ranks
  // and their combination are fge::median's and fge::quantile's (core/stats.h), so the values are
  // exactly theirs on a copy of the valid depths.
  std::vector<std::uint32_t>& low = scratch.band_histogram;
  std::int64_t low_bin = -1;
  auto select = [&](std::size_t k) { return kth_smallest_given_high(depth, k, high, low, &low_bin); };
  const OrderRanks far_ranks = quantile_ranks(count, config.reference_percentile / 100.0);
  const double far = interpolate(select(far_ranks.lo), select(far_ranks.hi), far_ranks.weight);
  const OrderRanks median = median_ranks(count);
  map.median_depth_mm = middle(select(median.lo), select(median.hi));
  if (config.reference_depth_mm > 0) {
    map.reference_depth_mm = config.reference_depth_mm;
  } else if (config.reference_band_mm > 0) {
    // Band: far - band_mm <= z <= far, compared in double; as floats (exact: lo_f is the lower
    // edge rounded up to a float, far_f the upper one rounded down) the count vectorises.
    const float lo_f = float_ceiling(far - config.reference_band_mm);
    const float far_f = float_floor(far);
    std::uint32_t below_count = 0, inside_count = 0;
    for (float z : depth) {
      const bool ok = positive_finite_bits(float_bits(z));
      below_count += ok & (z < lo_f) ? 1u : 0u;
      inside_count += ok & (z <= far_f) & (z >= lo_f) ? 1u : 0u;
    }
    const std::size_t below = below_count, inside = inside_count;
    const OrderRanks band = median_ranks(inside);
    map.reference_depth_mm = inside == 0 ? far : middle(select(below + band.lo), select(below + band.hi));
  } else {
    map.reference_depth_mm = far;
  }
  map.height.resize(depth_mm.width(), depth_mm.height());
  map.valid.resize(depth_mm.width(), depth_mm.height());
  const float z_ref = static_cast<float>(map.reference_depth_mm);
  const std::size_t n = depth_mm.pixels().size();
  const float* d = depth_mm.data();
  float* height = map.height.data();
  std::uint8_t* ok = map.valid.data();
  // Every pixel written: heights of invalid pixels are 0, as a freshly reset map has them.
  // Two loops of one output type each, on the bits, so that both vectorise.
  for (std::size_t k = 0; k < n; ++k) {
    std::uint32_t u;
    std::memcpy(&u, d + k, 4);
    ok[k] = positive_finite_bits(u) ? 1 : 0;
  }
  for (std::size_t k = 0; k < n; ++k) {
    std::uint32_t u;
    std::memcpy(&u, d + k, 4);
    const float diff = z_ref - d[k];
    std::uint32_t hu;
    std::memcpy(&hu, &diff, 4);
    hu &= positive_finite_bits(u) ? 0xffffffffu : 0u;  // invalid: +0.0f
    std::memcpy(height + k, &hu, 4);
  }
  if (config.background) {
    const Image<float>& bg = *config.background;
    if (bg.size() != depth_mm.size())
      throw Error(config.background_path.empty() ? "--background" : config.background_path,
                  "background is " + std::to_string(bg.width()) + "x" + std::to_string(bg.height()) +
                      " but the depth is " + std::to_string(depth_mm.width()) + "x" + std::to_string(depth_mm.height()));
    for (std::size_t k = 0; k < n; ++k) {
      const float b = bg.data()[k];
      if (ok[k] && std::isfinite(b) && b > 0.0f) height[k] = b - d[k];
    }
  }
  const int valid_count = static_cast<int>(count);  // collect_valid counted the same test
  map.valid_count = valid_count;
  map.model = HeightModel{0, 0, -1, map.reference_depth_mm};
  map.reference = config.background ? "background" : "depth";
}

void heights_from_plane(const Image<float>& depth_mm, const CameraIntrinsics& camera, const Eigen::Vector3d& normal,
                        double offset, HeightMap& map) {
  if (map.height.size() != depth_mm.size()) throw Error("depth", "height map and depth differ in size");
  map.model = HeightModel{normal.x() / camera.fx, normal.y() / camera.fy,
                          normal.z() - normal.x() * camera.cx / camera.fx - normal.y() * camera.cy / camera.fy, offset};
  map.reference = "floor plane";
  const float a = static_cast<float>(map.model.a), b = static_cast<float>(map.model.b),
              c = static_cast<float>(map.model.c), d = static_cast<float>(map.model.d);
  const int W = depth_mm.width(), H = depth_mm.height();
  for (int y = 0; y < H; ++y) {
    const float* __restrict z = depth_mm.row(y);
    const std::uint8_t* __restrict ok = map.valid.row(y);
    float* __restrict h = map.height.row(y);
    const float row = b * y + c;
    // Branch-free (invalid: +0.0f, as the map has them) and unaliased, so that it vectorises.
    for (int x = 0; x < W; ++x) {
      const float v = z[x] * (a * static_cast<float>(x) + row) + d;
      std::uint32_t u;
      std::memcpy(&u, &v, 4);
      u &= ok[x] ? 0xffffffffu : 0u;
      std::memcpy(h + x, &u, 4);
    }
  }
}

}  // namespace fge::pipeline
