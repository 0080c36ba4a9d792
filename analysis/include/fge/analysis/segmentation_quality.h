#pragma once
// How well candidates are single objects (issue 11), on generated scenes where the sensor's
// instance map is the truth.
//  - Purity: the share of candidates of which at least `pure_share` of the pixels belong to one
//    part (the bin counts as one "part": a candidate on the floor or a wall is pure but not a part).
//  - Recall: the share of top-layer parts found as a pure candidate of that part. A part is top
//    layer when it shows at least min_part_px pixels and at most max_occluded_share of its
//    visible outline touches a part nearer the camera (by more than 2 mm).
//  - On the bin: candidates whose majority is the bin, and grasps whose pixel sees a bin wall or
//    rim (the bin at least wall_height_mm above the floor's top).

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "fge/core/image.h"
#include "fge/pipeline/pipeline.h"

namespace fge::analysis {

struct SegmentationQualityConfig {
  double pure_share = 0.9;
  int min_part_px = 150;
  double max_occluded_share = 0.05;
  double wall_height_mm = 3.0;
};

struct SegmentationQuality {
  int candidates = 0, pure_candidates = 0, bin_candidates = 0;
  int top_layer_parts = 0, found_parts = 0;
  int grasps = 0, grasps_on_bin_wall = 0;
  double purity() const { return candidates ? double(pure_candidates) / candidates : 1.0; }
  double recall() const { return top_layer_parts ? double(found_parts) / top_layer_parts : 1.0; }
};

// `instance`: the sensor's instance map (0 = nothing, bin_id = the bin, else a part); `ideal_depth`
// its noise-free depth; `camera_pose` camera -> world with the floor's top at world z = 0.
SegmentationQuality measure_segmentation(const pipeline::PipelineResult& result, const Image<std::uint16_t>& instance,
                                         const Image<float>& ideal_depth, const CameraIntrinsics& camera,
                                         const Eigen::Isometry3d& camera_pose, int bin_id,
                                         const SegmentationQualityConfig& config = {});

}  // namespace fge::analysis
