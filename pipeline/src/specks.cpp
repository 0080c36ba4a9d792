#include "fge/pipeline/specks.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

namespace fge::pipeline {
namespace {

constexpr std::uint8_t kUnvisited = 0, kKept = 1, kRemoved = 2, kInRegion = 3, kRing = 4;

inline bool measured(float z) { return z > 0.0f && z <= std::numeric_limits<float>::max(); }

// Junk is not smooth: the ARC frame's specks step 2-3 mm between neighbours at 185 mm, more than
// tau, and pieces of one speck cut apart by such steps each have the others as (nearer) neighbours.
// Two neighbours join when their depths differ by at most max(tau, kRelativeContinuity x the nearer
// depth). A larger continuity only joins more into one region; the step rule still decides, and a
// region joined to its surroundings is no speck.
constexpr float kRelativeContinuity = 0.02f;

}  // namespace

nlohmann::json to_json(const SpeckFilter& f) {
  return {{"max_px", f.max_px},
          {"min_aspect", f.min_aspect},
          {"continuity_mm", f.continuity_mm},
          {"islands", f.islands},
          {"pixels_removed", f.pixels}};
}

SpeckFilter find_specks(const Image<float>& depth_mm, const CameraIntrinsics& camera, int max_px, double min_aspect,
                        double continuity_mm, SpeckScratch& s) {
  SpeckFilter out;
  out.max_px = max_px;
  out.min_aspect = min_aspect;
  out.continuity_mm = continuity_mm;
  s.removed.clear();
  if (max_px <= 0 || depth_mm.empty()) return out;
  const int W = depth_mm.width(), H = depth_mm.height();
  const std::size_t n = static_cast<std::size_t>(W) * H;
  const float* z = depth_mm.data();
  const float c = static_cast<float>(continuity_mm);
  // Seeds: a measured pixel with a measured 8-neighbour farther by more than c. Every speck has one
  // (its nearest ring pixel is farther by more than the step, which is at least c). The 3 x 3 maximum
  // of the measured depths (unmeasured as 0), rows first.
  s.near_max.resize(n);
  for (int y = 0; y < H; ++y) {
    const float* zr = z + static_cast<std::size_t>(y) * W;
    float* m = s.near_max.data() + static_cast<std::size_t>(y) * W;
    for (int x = 0; x < W; ++x) {
      const float l = x > 0 ? zr[x - 1] : 0.0f, r = x + 1 < W ? zr[x + 1] : 0.0f;
      const float a = measured(l) ? l : 0.0f, b = measured(zr[x]) ? zr[x] : 0.0f, d = measured(r) ? r : 0.0f;
      m[x] = std::max(a, std::max(b, d));
    }
  }
  s.state.assign(n, kUnvisited);
  for (int y = 0; y < H; ++y) {
    const float* zr = z + static_cast<std::size_t>(y) * W;
    const float* m0 = y > 0 ? s.near_max.data() + static_cast<std::size_t>(y - 1) * W : nullptr;
    const float* m1 = s.near_max.data() + static_cast<std::size_t>(y) * W;
    const float* m2 = y + 1 < H ? s.near_max.data() + static_cast<std::size_t>(y + 1) * W : nullptr;
    for (int x = 0; x < W; ++x) {
      const float zp = zr[x];
      float nb = m1[x];
      if (m0) nb = std::max(nb, m0[x]);
      if (m2) nb = std::max(nb, m2[x]);
      const std::size_t seed = static_cast<std::size_t>(y) * W + x;
      if (!measured(zp) || !(nb - zp > c) || s.state[seed] != kUnvisited) continue;
      // The seed's region, given up (kept) once larger than max_px or joined to an earlier region
      // that was (a region is visited whole, so meeting a kept pixel means it was too large).
      s.region.clear();
      s.stack.clear();
      s.stack.push_back(static_cast<int>(seed));
      s.state[seed] = kInRegion;
      bool large = false;
      while (!s.stack.empty() && !large) {
        const int i = s.stack.back();
        s.stack.pop_back();
        s.region.push_back(i);
        if (static_cast<int>(s.region.size()) > max_px) {
          large = true;
          break;
        }
        const int px = i % W, py = i / W;
        const float zi = z[i];
        const int nbs[4] = {px > 0 ? i - 1 : -1, px + 1 < W ? i + 1 : -1, py > 0 ? i - W : -1, py + 1 < H ? i + W : -1};
        for (int j : nbs) {
          if (j < 0 || !measured(z[j]) || !(std::fabs(z[j] - zi) <= std::max(c, kRelativeContinuity * std::min(z[j], zi))))
            continue;
          if (s.state[j] == kInRegion) continue;
          if (s.state[j] != kUnvisited) {
            large = true;
            break;
          }
          s.state[j] = kInRegion;
          s.stack.push_back(j);
        }
      }
      if (large) {
        for (int i : s.region) s.state[i] = kKept;
        for (int i : s.stack) s.state[i] = kKept;
        continue;
      }
      // The ring: the measured 8-neighbours outside the region, each once.
      double sum = 0.0;
      float zmax = 0.0f;
      s.stack.clear();
      for (int i : s.region) {
        sum += z[i];
        zmax = std::max(zmax, z[i]);
        const int px = i % W, py = i / W;
        for (int v = std::max(py - 1, 0); v <= std::min(py + 1, H - 1); ++v)
          for (int u = std::max(px - 1, 0); u <= std::min(px + 1, W - 1); ++u) {
            const int j = v * W + u;
            if (s.state[j] == kInRegion || s.state[j] == kRemoved || s.state[j] == kRing || !measured(z[j])) continue;
            s.ring_state.push_back(s.state[j]);
            s.state[j] = kRing;
            s.stack.push_back(j);
          }
      }
      const double pixels = static_cast<double>(s.region.size());
      const double width_mm = std::sqrt(pixels) * (sum / pixels) / camera.fx;
      const double step = std::max(continuity_mm, min_aspect * width_mm);
      int close = 0;  // ring pixels not farther by more than the step
      for (std::size_t k = 0; k < s.stack.size(); ++k) {
        close += !(static_cast<double>(z[s.stack[k]]) - zmax > step);
        s.state[s.stack[k]] = s.ring_state[k];
      }
      s.ring_state.clear();
      const int ring = static_cast<int>(s.stack.size());
      const bool speck = ring > 0 && close <= ring / 10;
      for (int i : s.region) s.state[i] = speck ? kRemoved : kKept;
      if (speck) {
        ++out.islands;
        out.pixels += static_cast<int>(s.region.size());
        std::sort(s.region.begin(), s.region.end());
        s.removed.insert(s.removed.end(), s.region.begin(), s.region.end());
      }
    }
  }
  return out;
}

}  // namespace fge::pipeline
