#pragma once
// Junk specks (issue 11): a real sensor returns small islands of pixels far nearer than everything
// around them -- decoding errors of a structured-light pattern, multipath, dust. On the ARC 2017
// tote frame there are 16 such islands of 4-73 px, hundreds of mm "above" the tote, and two of them
// gave two-finger grasps their whole contact count. The pipeline removes them from the depth once,
// before the height map, so that every later stage (noise patches aside: they are measured first,
// to set the continuity below) sees the same frame: such a pixel counts as unmeasured.
//
// A speck is a region of measured pixels, 4-connected through neighbours whose depths differ by at
// most max(`continuity_mm`, 2 % of the nearer depth) (continuity_mm: the segmentation's tau,
// config.segmentation.edge_threshold_mm, or its auto rule at the noisiest depth bin), with
//  - at most DepthInputConfig::speck_max_px pixels (0 = no filter), and
//  - its measured 8-neighbours outside it (its ring) farther than its farthest pixel by more than
//    max(continuity_mm, speck_min_aspect x its width), width = sqrt(pixels) x depth / f_x (mm, at
//    the region's farthest depth): a solid object standing in a pile is not that many times taller
//    than wide, while junk floats tens to thousands of widths in front of the surface behind it.
//    A tenth of the ring (rounded down) may be nearer: junk borders other junk (on the ARC frame a
//    40 px speck at 185 mm in a 605 mm surface has one junk pixel at 225 mm beside it).
// The rule scales with the frame itself (the pixel pitch at the speck's depth, the noise through
// tau); a region with no measured neighbour at all is kept (nothing to compare it with). Regions
// are visited in raster order of their first pixel; a speck removed earlier counts as unmeasured
// for the ones after it (junk next to junk).

#include <cstdint>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "fge/core/camera.h"
#include "fge/core/image.h"

namespace fge::pipeline {

struct SpeckFilter {
  int max_px = 0;             // the configuration that applied (0 = off)
  double min_aspect = 0.0;
  double continuity_mm = 0.0;  // the continuity used (tau)
  int islands = 0;             // specks removed
  int pixels = 0;              // their pixels
};

nlohmann::json to_json(const SpeckFilter& f);

struct SpeckScratch {
  std::vector<std::uint8_t> state;
  std::vector<float> near_max;  // the measured depths (else 0), then their 3-wide row maxima (2 x pixels)
  std::vector<std::uint8_t> flags;  // one row's seed test
  std::vector<int> seeds;           // the seeds, raster order
  std::vector<int> stack, region;
  std::vector<std::uint8_t> ring_state;
  std::vector<int> removed;     // after find_specks: the specks' pixels (y * width + x), raster order of regions
};

// Finds the specks of `depth_mm` (0 / non-finite / negative = unmeasured); their pixels are left in
// scratch.removed. Does not change the depth.
SpeckFilter find_specks(const Image<float>& depth_mm, const CameraIntrinsics& camera, int max_px, double min_aspect,
                        double continuity_mm, SpeckScratch& scratch);

}  // namespace fge::pipeline
