#include "fge/pipeline/specks.h"

#include <algorithm>
#include <cmath>
#include <cstring>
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
  if (!(camera.fx > 0)) return out;
  // Seeds: a measured pixel p with a measured 8-neighbour farther by more than max(c, k z_p),
  // k = min_aspect / f_x. Every speck has one: at least one ring pixel q lies farther than the
  // speck's farthest pixel by more than the step, and q borders some p of the speck, so
  // z_q - z_p > step >= max(c, min_aspect x sqrt(px) x z_max / f_x) >= max(c, k z_p). Branch-free
  // passes (they vectorise): the measured depths (unmeasured as 0), their 3-wide row maximum, then
  // per row the 3 x 3 maximum and the seed test.
  const float k = static_cast<float>(min_aspect / camera.fx);
  s.near_max.resize(2 * n);
  float* const clean = s.near_max.data();
  float* const row_max = clean + n;
  for (std::size_t i = 0; i < n; ++i) {
    const float v = z[i];
    clean[i] = measured(v) ? v : 0.0f;
  }
  for (int y = 0; y < H; ++y) {
    const float* __restrict cr = clean + static_cast<std::size_t>(y) * W;
    float* __restrict m = row_max + static_cast<std::size_t>(y) * W;
    m[0] = W > 1 ? std::max(cr[0], cr[1]) : cr[0];
    for (int x = 1; x + 1 < W; ++x) m[x] = std::max(cr[x - 1], std::max(cr[x], cr[x + 1]));
    if (W > 1) m[W - 1] = std::max(cr[W - 2], cr[W - 1]);
  }
  s.seeds.clear();
  s.flags.assign(static_cast<std::size_t>(W) + 8, 0);  // 8 spare zero bytes for the word scan
  for (int y = 0; y < H; ++y) {
    const float* __restrict cr = clean + static_cast<std::size_t>(y) * W;
    const float* __restrict m1 = row_max + static_cast<std::size_t>(y) * W;
    const float* __restrict m0 = y > 0 ? m1 - W : m1;
    const float* __restrict m2 = y + 1 < H ? m1 + W : m1;
    std::uint8_t* __restrict flag = s.flags.data();
    for (int x = 0; x < W; ++x) {
      const float zp = cr[x];
      const float nb = std::max(m0[x], std::max(m1[x], m2[x]));
      flag[x] = (zp > 0.0f) & (nb - zp > std::max(c, k * zp));
    }
    for (int x = 0; x < W; x += 8) {
      std::uint64_t word;
      std::memcpy(&word, flag + x, 8);
      if (word == 0) continue;
      for (int u = x; u < std::min(x + 8, W); ++u)
        if (flag[u]) s.seeds.push_back(y * W + u);
    }
  }
  s.state.assign(n, kUnvisited);
  for (const int seed_index : s.seeds) {
    {
      const std::size_t seed = static_cast<std::size_t>(seed_index);
      if (s.state[seed] != kUnvisited) continue;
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
      float zmax = 0.0f;
      s.stack.clear();
      for (int i : s.region) {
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
      const double width_mm = std::sqrt(pixels) * zmax / camera.fx;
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
