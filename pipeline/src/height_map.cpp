#include "fge/pipeline/height_map.h"

#include <algorithm>
#include <cmath>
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

double percentile(std::vector<float> values, double p) {
  const std::size_t k = static_cast<std::size_t>(std::llround(p / 100.0 * (values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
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
  return percentile(std::move(v), 50.0);
}

HeightMap make_height_map(const Image<float>& depth_mm, const HeightMapConfig& config) {
  if (!std::isfinite(config.reference_depth_mm) || config.reference_depth_mm < 0)
    throw Error("--reference-depth", "must be a positive depth in mm (or 0 to estimate it)");
  if (!(config.reference_percentile >= 0 && config.reference_percentile <= 100))
    throw Error("--reference-percentile", "must lie in [0, 100]");
  std::vector<float> valid = valid_depths(depth_mm);
  if (valid.empty()) throw Error("depth", "no valid pixel: every depth value is 0, NaN or negative");
  if (!(config.reference_band_mm >= 0) || !std::isfinite(config.reference_band_mm))
    throw Error("height_map.reference_band_mm", "must be a non-negative number of mm");
  HeightMap map;
  if (config.reference_depth_mm > 0) {
    map.reference_depth_mm = config.reference_depth_mm;
  } else {
    const double far = percentile(valid, config.reference_percentile);
    std::vector<float> band;
    if (config.reference_band_mm > 0)
      for (float z : valid)
        if (z <= far && z >= far - config.reference_band_mm) band.push_back(z);
    map.reference_depth_mm = band.empty() ? far : percentile(std::move(band), 50.0);
  }
  map.height.reset(depth_mm.width(), depth_mm.height(), 0.0f);
  map.valid.reset(depth_mm.width(), depth_mm.height(), 0);
  const float z_ref = static_cast<float>(map.reference_depth_mm);
  for (std::size_t k = 0; k < depth_mm.pixels().size(); ++k) {
    const float z = depth_mm.pixels()[k];
    if (std::isfinite(z) && z > 0.0f) {
      map.height.pixels()[k] = z_ref - z;
      map.valid.pixels()[k] = 1;
      ++map.valid_count;
    }
  }
  return map;
}

}  // namespace fge::pipeline
