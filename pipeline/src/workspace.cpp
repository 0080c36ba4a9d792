#include "fge/pipeline/workspace.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <span>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/core/stats.h"
#include "runs.h"

namespace fge::pipeline {
namespace {

double radians(double deg) { return deg * std::numbers::pi / 180.0; }

// `count` indices spread evenly over `from` (all of them when it has no more).
void spread(const std::vector<int>& from, int count, std::vector<int>& out) {
  out.clear();
  const std::size_t n = from.size();
  if (n <= static_cast<std::size_t>(count)) {
    out = from;
    return;
  }
  for (int k = 0; k < count; ++k) out.push_back(from[n * k / count]);
}

struct Fit {
  Plane plane;
  Eigen::Vector3d centroid{0, 0, 0};
  double extent_mm = 0;
  bool ok = false;
};

// Least-squares plane through the patch centres `indices` (smallest principal axis), facing the camera.
Fit fit_plane(const std::vector<SurfacePatch>& patches, const std::vector<int>& indices) {
  Fit f;
  if (indices.size() < 3) return f;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : indices) mean += patches[i].point.cast<double>();
  mean /= static_cast<double>(indices.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i : indices) {
    const Eigen::Vector3d d = patches[i].point.cast<double>() - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  if (eig.info() != Eigen::Success) return f;
  Eigen::Vector3d n = eig.eigenvectors().col(0);
  if (n.dot(mean) > 0) n = -n;
  const Eigen::Vector3d axis = eig.eigenvectors().col(2);
  double lo = 1e300, hi = -1e300;
  for (int i : indices) {
    const double t = axis.dot(patches[i].point.cast<double>() - mean);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  f.plane.normal = n;
  f.plane.offset = -n.dot(mean);
  f.plane.patches = static_cast<int>(indices.size());
  f.centroid = mean;
  f.extent_mm = hi - lo;
  f.ok = n.allFinite();
  return f;
}

// a . b for 3-vectors exactly as Eigen evaluates Vector3f::dot, a0 b0 + (a1 b1 + a2 b2) (checked
// bit for bit on 2e7 random pairs), written out so that the plane tests on the patch columns
// below give the very bits the tests on single patches (and the search before them) gave.
inline float dot3(float ax, float ay, float az, float bx, float by, float bz) {
  return ax * bx + (ay * by + az * bz);
}
inline float dot3(const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return dot3(a.x(), a.y(), a.z(), b.x(), b.y(), b.z()); }

bool on_plane(const SurfacePatch& p, const Eigen::Vector3f& n, float offset, float tol, float cos_normal) {
  return std::fabs(dot3(n, p.point) + offset) < tol && dot3(n, p.normal) > cos_normal;
}

// Patch centres and normals as columns (x, y, z of the centre, then of the normal; `count` each),
// so that the plane tests over many patches vectorise.
struct Columns {
  const float* __restrict c[6];
  int count = 0;
};

// The columns of patches[at(k)] for k < count, stored in `store`.
template <class At>
Columns make_columns(const std::vector<SurfacePatch>& patches, int count, At at, std::vector<float>& store) {
  store.resize(6 * static_cast<std::size_t>(count));
  Columns c;
  c.count = count;
  float* col[6];
  for (int j = 0; j < 6; ++j) c.c[j] = col[j] = store.data() + static_cast<std::size_t>(j) * count;
  for (int k = 0; k < count; ++k) {
    const SurfacePatch& p = patches[at(k)];
    col[0][k] = p.point.x(), col[1][k] = p.point.y(), col[2][k] = p.point.z();
    col[3][k] = p.normal.x(), col[4][k] = p.normal.y(), col[5][k] = p.normal.z();
  }
  return c;
}

// on_plane's test on the k-th patch of the columns, both halves evaluated (no branch).
inline bool on_plane_at(const Columns& c, int k, const Eigen::Vector3f& n, float offset, float tol, float cos_normal) {
  const float distance = dot3(n.x(), n.y(), n.z(), c.c[0][k], c.c[1][k], c.c[2][k]) + offset;
  const float cos_angle = dot3(n.x(), n.y(), n.z(), c.c[3][k], c.c[4][k], c.c[5][k]);
  return (std::fabs(distance) < tol) & (cos_angle > cos_normal);
}

}  // namespace

void validate(const ContainerConfig& c) {
  auto check = [](bool ok, const char* key, const char* what) {
    if (!ok) throw Error(std::string("container.") + key, what);
  };
  check(c.max_faces >= 1 && c.max_faces <= 32, "max_faces", "must lie in [1, 32]");
  check(c.min_face_patches >= 3, "min_face_patches", "must be at least 3");
  check(c.min_face_extent_mm >= 0 && std::isfinite(c.min_face_extent_mm), "min_face_extent_mm", "must be >= 0 mm");
  check(c.max_face_behind_share >= 0 && c.max_face_behind_share <= 1, "max_face_behind_share", "must lie in [0, 1]");
  check(c.max_face_incidence_deg > 0 && c.max_face_incidence_deg < 90, "max_face_incidence_deg", "must lie in (0, 90)");
  check(c.normal_tolerance_deg > 0 && c.normal_tolerance_deg < 90, "normal_tolerance_deg", "must lie in (0, 90)");
  check(c.min_plane_tolerance_mm > 0 && std::isfinite(c.min_plane_tolerance_mm), "min_plane_tolerance_mm",
        "must be positive");
  check(c.floor_max_incidence_deg > 0 && c.floor_max_incidence_deg <= 90, "floor_max_incidence_deg",
        "must lie in (0, 90]");
  check(c.max_floor_normal_y >= -1 && c.max_floor_normal_y <= 1, "max_floor_normal_y", "must lie in [-1, 1]");
  check(c.wall_floor_tolerance_deg > 0 && c.wall_floor_tolerance_deg < 90, "wall_floor_tolerance_deg",
        "must lie in (0, 90)");
  check(c.floor_quantile >= 0 && c.floor_quantile < 1, "floor_quantile", "must lie in [0, 1)");
  check(c.min_floor_patches >= 1, "min_floor_patches", "must be at least 1");
  check(c.min_walls >= 0, "min_walls", "must be non-negative");
  check(std::isfinite(c.margin_mm), "margin_mm", "must be finite");
  check(c.max_hypotheses >= 1, "max_hypotheses", "must be at least 1");
  check(c.max_scored >= 1, "max_scored", "must be at least 1");
  check(c.refits >= 1, "refits", "must be at least 1");
}

nlohmann::json to_json(const ContainerConfig& c) {
  return {{"max_faces", c.max_faces},
          {"min_face_patches", c.min_face_patches},
          {"min_face_extent_mm", c.min_face_extent_mm},
          {"max_face_behind_share", c.max_face_behind_share},
          {"max_face_incidence_deg", c.max_face_incidence_deg},
          {"normal_tolerance_deg", c.normal_tolerance_deg},
          {"min_plane_tolerance_mm", c.min_plane_tolerance_mm},
          {"floor_max_incidence_deg", c.floor_max_incidence_deg},
          {"max_floor_normal_y", c.max_floor_normal_y},
          {"wall_floor_tolerance_deg", c.wall_floor_tolerance_deg},
          {"floor_quantile", c.floor_quantile},
          {"min_floor_patches", c.min_floor_patches},
          {"min_walls", c.min_walls},
          {"margin_mm", c.margin_mm},
          {"max_hypotheses", c.max_hypotheses},
          {"max_scored", c.max_scored},
          {"refits", c.refits}};
}

void from_json(const nlohmann::json& j, ContainerConfig& c, const std::string& source) {
  json::ObjectReader r(j, source, "container");
  r.read("max_faces", c.max_faces)
      .read("min_face_patches", c.min_face_patches)
      .read("min_face_extent_mm", c.min_face_extent_mm)
      .read("max_face_behind_share", c.max_face_behind_share)
      .read("max_face_incidence_deg", c.max_face_incidence_deg)
      .read("normal_tolerance_deg", c.normal_tolerance_deg)
      .read("min_plane_tolerance_mm", c.min_plane_tolerance_mm)
      .read("floor_max_incidence_deg", c.floor_max_incidence_deg)
      .read("max_floor_normal_y", c.max_floor_normal_y)
      .read("wall_floor_tolerance_deg", c.wall_floor_tolerance_deg)
      .read("floor_quantile", c.floor_quantile)
      .read("min_floor_patches", c.min_floor_patches)
      .read("min_walls", c.min_walls)
      .read("margin_mm", c.margin_mm)
      .read("max_hypotheses", c.max_hypotheses)
      .read("max_scored", c.max_scored)
      .read("refits", c.refits);
  r.finish();
}

nlohmann::json to_json(const Container& c) {
  auto plane = [](const Plane& p) {
    return nlohmann::json{{"normal", {p.normal.x(), p.normal.y(), p.normal.z()}},
                          {"offset_mm", p.offset},
                          {"patches", p.patches}};
  };
  nlohmann::json walls = nlohmann::json::array(), faces = nlohmann::json::array();
  for (const Plane& w : c.walls) walls.push_back(plane(w));
  for (const Plane& f : c.faces) faces.push_back(plane(f));
  return {{"found", c.found},
          {"floor_found", c.floor_found},
          {"message", c.message},
          {"floor", c.floor_found ? plane(c.floor) : nlohmann::json(nullptr)},
          {"floor_tilt_deg", c.floor_tilt_deg},
          {"rim_height_mm", c.rim_height_mm},
          {"walls", walls},
          {"faces", faces}};
}

Container find_container(const std::vector<SurfacePatch>& patches, double sigma_mm, const ContainerConfig& config) {
  Container c;
  ContainerScratch scratch;
  find_container(patches, sigma_mm, config, c, scratch);
  return c;
}

void find_container(const std::vector<SurfacePatch>& patches, double sigma_mm, const ContainerConfig& config,
                    Container& out, ContainerScratch& s) {
  validate(config);
  out = Container{};
  const float tol = static_cast<float>(std::max(config.min_plane_tolerance_mm, 4.0 * sigma_mm));
  const float cos_normal = static_cast<float>(std::cos(radians(config.normal_tolerance_deg)));
  const int n = static_cast<int>(patches.size());
  s.taken.assign(n, 0);
  const Columns all = make_columns(patches, n, [](int k) { return k; }, s.columns);
  s.hit.resize(n);
  // The patches not yet taken on the plane, in index order (those of the round's pool: taken
  // patches never return to it).
  auto collect_inliers = [&](const Eigen::Vector3f& normal, float offset) {
    const std::uint8_t* __restrict taken = s.taken.data();
    std::uint8_t* __restrict hit = s.hit.data();
    const Columns c = all;
    for (int k = 0; k < n; ++k) hit[k] = (taken[k] == 0) & on_plane_at(c, k, normal, offset, tol, cos_normal);
    s.inliers.resize(n);  // compacted without a branch (the hits are unpredictable)
    int* __restrict out = s.inliers.data();
    int count = 0;
    for (int k = 0; k < n; ++k) {
      out[count] = k;
      count += hit[k];
    }
    s.inliers.resize(count);
  };

  // 1. Container faces, one per round.
  for (int round = 0; round < config.max_faces; ++round) {
    s.pool.clear();
    for (int i = 0; i < n; ++i)
      if (!s.taken[i]) s.pool.push_back(i);
    if (static_cast<int>(s.pool.size()) < config.min_face_patches) break;
    spread(s.pool, config.max_hypotheses, s.hypotheses);
    spread(s.pool, config.max_scored, s.scored);
    const Columns scored = make_columns(patches, static_cast<int>(s.scored.size()),
                                        [&](int k) { return s.scored[k]; }, s.scored_columns);
    s.support.assign(s.hypotheses.size(), 0);
    for (std::size_t h = 0; h < s.hypotheses.size(); ++h) {
      const SurfacePatch& p = patches[s.hypotheses[h]];
      const float offset = -dot3(p.normal, p.point);
      int count = 0;
      for (int k = 0; k < scored.count; ++k) count += on_plane_at(scored, k, p.normal, offset, tol, cos_normal);
      s.support[h] = count;
    }
    s.order.resize(s.hypotheses.size());
    for (std::size_t h = 0; h < s.order.size(); ++h) s.order[h] = static_cast<int>(h);
    std::stable_sort(s.order.begin(), s.order.end(), [&](int a, int b) { return s.support[a] > s.support[b]; });
    const int tries = std::min<int>(config.refits, static_cast<int>(s.order.size()));
    for (int t = 0; t < tries; ++t) {
      const SurfacePatch& seed = patches[s.hypotheses[s.order[t]]];
      if (s.taken[s.hypotheses[s.order[t]]]) continue;  // explained by a face tried this round
      Eigen::Vector3f normal = seed.normal;
      float offset = -dot3(normal, seed.point);
      Fit fit;
      for (int iteration = 0; iteration < 2; ++iteration) {
        collect_inliers(normal, offset);
        fit = fit_plane(patches, s.inliers);
        if (!fit.ok) break;
        normal = fit.plane.normal.cast<float>();
        offset = static_cast<float>(fit.plane.offset);
      }
      if (!fit.ok) continue;
      collect_inliers(normal, offset);
      int behind = 0;
      for (int k = 0; k < n; ++k)
        behind += dot3(normal.x(), normal.y(), normal.z(), all.c[0][k], all.c[1][k], all.c[2][k]) + offset < -tol;
      for (int q : s.inliers) s.taken[q] = 1;
      // A plane seen edge-on (nearly through the camera: the line of sight to its centroid within
      // 90 - max_face_incidence_deg of it) is no surface but the mixed pixels along depth edges,
      // which lie on lines of sight.
      const bool seen = fit.plane.offset >= std::cos(radians(config.max_face_incidence_deg)) * fit.centroid.norm();
      if (seen && static_cast<int>(s.inliers.size()) >= config.min_face_patches &&
          fit.extent_mm >= config.min_face_extent_mm && behind <= config.max_face_behind_share * n) {
        fit.plane.patches = static_cast<int>(s.inliers.size());
        out.faces.push_back(fit.plane);
        break;
      }
    }
  }

  // 2. The floor's orientation.
  const double cos_floor = std::cos(radians(config.floor_max_incidence_deg));
  const Plane* up = nullptr;
  for (const Plane& f : out.faces) {
    // The face's incidence, taken as the angle between its normal and the optical axis.
    const double cos_incidence = -f.normal.z();
    if (cos_incidence < cos_floor || f.normal.y() > config.max_floor_normal_y) continue;
    if (!up || f.patches > up->patches) up = &f;
  }
  if (!up) {
    out.message = "no container: no floor (none of the " + std::to_string(out.faces.size()) +
                  " large planes found faces the camera upright)";
    return;
  }
  const Eigen::Vector3d floor_normal = up->normal;

  // 3. Walls.
  const double sin_wall = std::sin(radians(config.wall_floor_tolerance_deg));
  for (const Plane& f : out.faces)
    if (std::fabs(f.normal.dot(floor_normal)) < sin_wall) out.walls.push_back(f);

  // 4. The floor's level: the lowest patches facing along the floor normal, inside every wall.
  const Eigen::Vector3f nf = floor_normal.cast<float>();
  s.inliers.clear();
  s.levels.clear();
  for (int i = 0; i < n; ++i) {
    const SurfacePatch& p = patches[i];
    if (nf.dot(p.normal) <= cos_normal) continue;
    bool inside = true;
    for (const Plane& w : out.walls)
      inside = inside && w.normal.cast<float>().dot(p.point) + static_cast<float>(w.offset) > -tol;
    if (!inside) continue;
    s.inliers.push_back(i);
    s.levels.push_back(nf.dot(p.point));
  }
  if (static_cast<int>(s.levels.size()) < config.min_floor_patches) {
    out.message = "no container: no floor (only " + std::to_string(s.levels.size()) + " patches face along the floor normal inside the walls)";
    return;
  }
  std::vector<float> levels = s.levels;  // quantile_in_place reorders
  const double level = quantile_in_place(std::span<float>(levels), config.floor_quantile);
  out.floor.normal = floor_normal;
  out.floor.offset = -level;
  std::vector<int> at_level;
  for (std::size_t k = 0; k < s.inliers.size(); ++k)
    if (std::fabs(s.levels[k] - level) < tol) at_level.push_back(s.inliers[k]);
  out.floor.patches = static_cast<int>(at_level.size());
  if (at_level.size() >= 20) {
    const Fit fit = fit_plane(patches, at_level);
    if (fit.ok && fit.plane.normal.dot(floor_normal) > std::cos(radians(10.0))) out.floor = fit.plane;
  }
  out.floor_found = true;
  // The rim: the highest top (98th percentile above the floor) of the walls' patches.
  out.rim_height_mm = 0;
  for (const Plane& w : out.walls) {
    const Eigen::Vector3f nw = w.normal.cast<float>();
    const float dw = static_cast<float>(w.offset);
    s.levels.clear();
    for (const SurfacePatch& p : patches)
      if (on_plane(p, nw, dw, tol, cos_normal)) s.levels.push_back(static_cast<float>(out.floor.signed_distance(p.point.cast<double>())));
    if (!s.levels.empty())
      out.rim_height_mm = std::max(out.rim_height_mm, quantile_in_place(std::span<float>(s.levels), 0.98));
  }
  out.floor_tilt_deg = std::acos(std::clamp(-out.floor.normal.z(), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  out.found = static_cast<int>(out.walls.size()) >= config.min_walls;
  out.message = (out.found ? "container found: " : "no container: ") + std::to_string(out.walls.size()) +
                " wall(s) (at least " + std::to_string(config.min_walls) + " needed), floor tilted " +
                std::to_string(static_cast<int>(std::lround(out.floor_tilt_deg))) + " degrees from the optical axis";
}

void container_inside(const Image<float>& depth_mm, const CameraIntrinsics& camera, const Container& container,
                      const ContainerConfig& config, Image<std::uint8_t>& inside) {
  ContainerScratch scratch;
  container_inside(depth_mm, camera, container, config, inside, scratch);
}

void container_inside(const Image<float>& depth_mm, const CameraIntrinsics& camera, const Container& container,
                      const ContainerConfig& config, Image<std::uint8_t>& inside, ContainerScratch& scratch) {
  const int W = depth_mm.width(), H = depth_mm.height();
  inside.resize(W, H);
  if (!container.found) {
    std::fill(inside.pixels().begin(), inside.pixels().end(), std::uint8_t{1});
    return;
  }
  // n . P + d with P = z r, r = ((x - cx) / fx, (y - cy) / fy, 1): z (a x + b y + c) + d.
  using Linear = ContainerScratch::Linear;
  auto linear = [&](const Plane& p) {
    return Linear{static_cast<float>(p.normal.x() / camera.fx), static_cast<float>(p.normal.y() / camera.fy),
                  static_cast<float>(p.normal.z() - p.normal.x() * camera.cx / camera.fx -
                                     p.normal.y() * camera.cy / camera.fy),
                  static_cast<float>(p.offset)};
  };
  const Linear floor = linear(container.floor);
  const float margin = static_cast<float>(config.margin_mm);
  // Below the rim (when the walls showed one): what stands higher is the rim itself or beyond it.
  const float top = container.rim_height_mm > config.margin_mm ? static_cast<float>(container.rim_height_mm) - margin
                                                                : std::numeric_limits<float>::infinity();
  // Measured pixels below the rim and in front of every wall, in pieces of a row: each plane's
  // test ANDs into a 32-bit mask per pixel (free of branches, so it vectorises, and packed into
  // bytes once), while the piece stays in the cache. Unmeasured pixels are 0 here and decided
  // below (inside when enclosed by the inside). Per plane a column table holds a x (the very
  // product the test uses), so a pixel costs z (a x + b y + c) + d without converting x.
  const std::size_t planes = 1 + container.walls.size();
  std::vector<Linear>& lin = scratch.inside_planes;
  lin.assign(1, floor);
  for (const Plane& plane : container.walls) lin.push_back(linear(plane));
  std::vector<float>& ax = scratch.inside_columns;
  ax.resize(planes * static_cast<std::size_t>(W));
  for (std::size_t p = 0; p < planes; ++p)
    for (int x = 0; x < W; ++x) ax[p * W + x] = lin[p].a * static_cast<float>(x);
  constexpr int kPiece = 256;
  std::uint32_t mask[kPiece];
  for (int y = 0; y < H; ++y) {
    for (int x0 = 0; x0 < W; x0 += kPiece) {
      const int n = std::min(kPiece, W - x0);
      const float* __restrict z = depth_mm.row(y) + x0;
      {
        const float* __restrict a = ax.data() + x0;
        const float by = floor.b * y;
        for (int x = 0; x < n; ++x) {
          std::uint32_t bits;
          std::memcpy(&bits, z + x, 4);
          const bool measured = bits - 1u < 0x7f7fffffu;  // positive and finite
          mask[x] = measured & (z[x] * (a[x] + by + floor.c) + floor.d < top) ? ~0u : 0u;
        }
      }
      for (std::size_t p = 1; p < planes; ++p) {
        const Linear w = lin[p];
        const float* __restrict a = ax.data() + p * W + x0;
        const float by = w.b * y;
        for (int x = 0; x < n; ++x) mask[x] &= z[x] * (a[x] + by + w.c) + w.d >= margin ? ~0u : 0u;
      }
      std::uint8_t* __restrict out = inside.row(y) + x0;
      for (int x = 0; x < n; ++x) out[x] = static_cast<std::uint8_t>(mask[x] & 1u);
    }
  }
  // One region: specks in front of every wall plane but outside the bin (things beyond an unseen
  // wall) are dropped; shadows and unmeasured surfaces within it are filled.
  keep_largest_region_filled(inside, scratch);
}

void keep_largest_region_filled(Image<std::uint8_t>& mask, ContainerScratch& s) {
  const int W = mask.width(), H = mask.height();
  // The set pixels' runs, joined into 8-connected regions (roots: each region's first run).
  auto& runs = s.region_runs;
  runs.clear();
  s.region_rows.assign(H + 1, 0);
  for (int y = 0; y < H; ++y) {
    s.region_rows[y] = static_cast<int>(runs.size());
    run_regions::append_row(mask.row(y), W, y, runs);
  }
  s.region_rows[H] = static_cast<int>(runs.size());
  run_regions::join_rows(runs, s.region_rows, H, /*eight=*/true);
  s.area.assign(runs.size(), 0);
  for (int r = 0; r < static_cast<int>(runs.size()); ++r)
    s.area[run_regions::find(runs, r)] += runs[r].x1 - runs[r].x0 + 1;
  int best = -1, best_area = 0;
  for (int r = 0; r < static_cast<int>(runs.size()); ++r)
    if (runs[r].parent == r && s.area[r] > best_area) best = r, best_area = s.area[r];
  if (best < 0) {
    std::fill(mask.pixels().begin(), mask.pixels().end(), std::uint8_t{0});
    return;
  }
  // The rest (every pixel not in the region) as runs: the gaps between the region's runs in each
  // row, joined 4-connected; its pieces that reach the border are the outside.
  auto& rest = s.rest_runs;
  rest.clear();
  s.rest_rows.assign(H + 1, 0);
  for (int y = 0; y < H; ++y) {
    s.rest_rows[y] = static_cast<int>(rest.size());
    int next = 0;  // first column not yet covered
    for (int r = s.region_rows[y]; r < s.region_rows[y + 1]; ++r) {
      if (run_regions::find(runs, r) != best) continue;
      if (runs[r].x0 > next) rest.push_back({y, next, runs[r].x0 - 1, static_cast<int>(rest.size())});
      next = runs[r].x1 + 1;
    }
    if (next < W) rest.push_back({y, next, W - 1, static_cast<int>(rest.size())});
  }
  s.rest_rows[H] = static_cast<int>(rest.size());
  run_regions::join_rows(rest, s.rest_rows, H, /*eight=*/false);
  s.reaches_border.assign(rest.size(), 0);
  for (int r = 0; r < static_cast<int>(rest.size()); ++r) {
    const auto& run = rest[r];
    if (run.y == 0 || run.y == H - 1 || run.x0 == 0 || run.x1 == W - 1)
      s.reaches_border[run_regions::find(rest, r)] = 1;
  }
  std::fill(mask.pixels().begin(), mask.pixels().end(), std::uint8_t{1});
  for (int r = 0; r < static_cast<int>(rest.size()); ++r)
    if (s.reaches_border[run_regions::find(rest, r)])
      std::memset(mask.row(rest[r].y) + rest[r].x0, 0, static_cast<std::size_t>(rest[r].x1 - rest[r].x0 + 1));
}

}  // namespace fge::pipeline
