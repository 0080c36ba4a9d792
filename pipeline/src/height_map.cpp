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

namespace fge::pipeline {
namespace {

std::vector<float> valid_depths(const Image<float>& depth_mm) {
  std::vector<float> v;
  v.reserve(depth_mm.pixels().size());
  for (float d : depth_mm.pixels())
    if (std::isfinite(d) && d > 0.0f) v.push_back(d);
  return v;
}

// Compacts the positive finite depths into `out` (sized to the image once), returns how many.
std::size_t collect_valid(const Image<float>& depth_mm, std::vector<float>& out) {
  const std::size_t n = depth_mm.pixels().size();
  if (out.size() < n) out.resize(n);
  const float* d = depth_mm.data();
  float* o = out.data();
  std::size_t m = 0;
  // Branch-free: write every value, advance only past valid ones (NaN fails both tests).
  for (std::size_t k = 0; k < n; ++k) {
    const float z = d[k];
    o[m] = z;
    m += (z > 0.0f) & (z < std::numeric_limits<float>::infinity());
  }
  return m;
}

// The k-th smallest of positive finite floats, exactly, by a two-level radix select on their bit
// patterns (which order like the values): two passes, however many values are equal.
float kth_smallest(std::span<const float> values, std::size_t k, std::vector<std::uint32_t>& count) {
  count.assign(1 << 16, 0);
  auto bits = [](float v) {
    std::uint32_t u;
    std::memcpy(&u, &v, 4);
    return u;
  };
  for (float v : values) ++count[bits(v) >> 16];
  std::uint32_t high = 0;
  for (std::size_t seen = 0;; ++high) {
    if (seen + count[high] > k) {
      k -= seen;
      break;
    }
    seen += count[high];
  }
  std::fill(count.begin(), count.end(), 0);
  for (float v : values)
    if ((bits(v) >> 16) == high) ++count[bits(v) & 0xffff];
  std::uint32_t low = 0;
  for (std::size_t seen = 0;; ++low) {
    if (seen + count[low] > k) break;
    seen += count[low];
  }
  const std::uint32_t u = (high << 16) | low;
  float v;
  std::memcpy(&v, &u, 4);
  return v;
}

float kth_smallest(const std::vector<float>& values, std::size_t k) {
  std::vector<std::uint32_t> count;
  return kth_smallest(std::span<const float>(values), k, count);
}

double percentile(std::span<const float> values, double p, std::vector<std::uint32_t>& count) {
  return kth_smallest(values, static_cast<std::size_t>(std::llround(p / 100.0 * (values.size() - 1))), count);
}

}  // namespace

nlohmann::json to_json(const HeightMapConfig& c) {
  return {{"reference_depth_mm", c.reference_depth_mm},
          {"reference_percentile", c.reference_percentile},
          {"reference_band_mm", c.reference_band_mm}};
}

void from_json(const nlohmann::json& j, HeightMapConfig& c, const std::string& source) {
  try {
    c.reference_depth_mm = j.value("reference_depth_mm", c.reference_depth_mm);
    c.reference_percentile = j.value("reference_percentile", c.reference_percentile);
    c.reference_band_mm = j.value("reference_band_mm", c.reference_band_mm);
  } catch (const nlohmann::json::exception& e) {
    throw Error(source, std::string("height_map section: ") + e.what());
  }
}

double median_valid_depth(const Image<float>& depth_mm) {
  std::vector<float> v = valid_depths(depth_mm);
  if (v.empty()) throw Error("depth", "no valid pixel");
  return kth_smallest(v, (v.size() - 1) / 2);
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
  const std::size_t count = collect_valid(depth_mm, scratch.valid_depths);
  const std::span<const float> valid(scratch.valid_depths.data(), count);
  if (valid.empty()) throw Error("depth", "no valid pixel: every depth value is 0, NaN or negative");
  if (!(config.reference_band_mm >= 0) || !std::isfinite(config.reference_band_mm))
    throw Error("height_map.reference_band_mm", "must be a non-negative number of mm");
  std::vector<std::uint32_t>& hist = scratch.histogram;
  const double far = percentile(valid, config.reference_percentile, hist);
  map.median_depth_mm = kth_smallest(valid, (valid.size() - 1) / 2, hist);
  if (config.reference_depth_mm > 0) {
    map.reference_depth_mm = config.reference_depth_mm;
  } else {
    std::vector<float>& band = scratch.band;
    band.clear();
    if (config.reference_band_mm > 0)
      for (float z : valid)
        if (z <= far && z >= far - config.reference_band_mm) band.push_back(z);
    map.reference_depth_mm = band.empty() ? far : kth_smallest(std::span<const float>(band), (band.size() - 1) / 2, hist);
  }
  map.height.resize(depth_mm.width(), depth_mm.height());
  map.valid.resize(depth_mm.width(), depth_mm.height());
  const float z_ref = static_cast<float>(map.reference_depth_mm);
  const std::size_t n = depth_mm.pixels().size();
  const float* d = depth_mm.data();
  float* height = map.height.data();
  std::uint8_t* ok = map.valid.data();
  int valid_count = 0;
  // Every pixel written: heights of invalid pixels are 0, as a freshly reset map has them.
  for (std::size_t k = 0; k < n; ++k) {
    const float z = d[k];
    const bool v = (z > 0.0f) & (z < std::numeric_limits<float>::infinity());
    height[k] = v ? z_ref - z : 0.0f;
    ok[k] = v ? 1 : 0;
    valid_count += v;
  }
  map.valid_count = valid_count;
}

}  // namespace fge::pipeline
