#include "fge/analysis/segmentation_quality.h"

#include <algorithm>
#include <map>

namespace fge::analysis {

SegmentationQuality measure_segmentation(const pipeline::PipelineResult& result, const Image<std::uint16_t>& instance,
                                         const Image<float>& ideal_depth, const CameraIntrinsics& camera,
                                         const Eigen::Isometry3d& camera_pose, int bin_id,
                                         const SegmentationQualityConfig& config) {
  SegmentationQuality q;
  const pipeline::Segmentation& seg = result.segmentation;
  const int W = instance.width(), H = instance.height();

  // Top-layer parts: visible pixels and outline pixels touching a nearer part.
  std::map<int, int> visible, outline, occluded;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int id = instance(x, y);
      if (id == 0 || id == bin_id) continue;
      ++visible[id];
      bool edge = false, under = false;
      const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
      for (int k = 0; k < 4; ++k) {
        if (nx[k] < 0 || ny[k] < 0 || nx[k] >= W || ny[k] >= H) continue;
        const int other = instance(nx[k], ny[k]);
        if (other == id) continue;
        edge = true;
        if (other != 0 && other != bin_id && ideal_depth(nx[k], ny[k]) < ideal_depth(x, y) - 2.0f) under = true;
      }
      outline[id] += edge;
      occluded[id] += under;
    }
  std::vector<int> top;
  for (const auto& [id, count] : visible)
    if (count >= config.min_part_px && occluded[id] <= config.max_occluded_share * outline[id]) top.push_back(id);
  q.top_layer_parts = static_cast<int>(top.size());

  // Candidates: their majority instance and its share.
  std::vector<int> found;
  for (const pipeline::Candidate& c : seg.candidates) {
    std::map<int, int> counts;
    for (int y = c.bounds.y; y < c.bounds.bottom(); ++y)
      for (int x = c.bounds.x; x < c.bounds.right(); ++x)
        if (seg.labels(x, y) == c.label) ++counts[instance(x, y)];
    int best = 0, best_count = -1;
    for (const auto& [id, count] : counts)
      if (count > best_count) best = id, best_count = count;
    ++q.candidates;
    const bool pure = best_count >= config.pure_share * c.area_px;
    q.pure_candidates += pure;
    q.bin_candidates += best == bin_id;
    if (pure && best != bin_id && best != 0) found.push_back(best);
  }
  for (int id : top) q.found_parts += std::find(found.begin(), found.end(), id) != found.end();

  // Grasps on a wall or rim.
  for (const pipeline::Grasp& g : result.grasps) {
    ++q.grasps;
    if (instance(g.x, g.y) != bin_id) continue;
    const double z = ideal_depth(g.x, g.y);
    const Eigen::Vector3d p((g.x - camera.cx) / camera.fx * z, (g.y - camera.cy) / camera.fy * z, z);
    q.grasps_on_bin_wall += (camera_pose * p).z() >= config.wall_height_mm;
  }
  return q;
}

}  // namespace fge::analysis
