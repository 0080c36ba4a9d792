#pragma once
// The container found from the depth alone (issue 11, `--workspace auto`): its walls and floor as
// planes fitted robustly to the frame's surface patches (noise.h), and the inside region where
// candidates may come from. Deterministic: hypotheses are the patches' own planes, spread evenly.
//
//  1. Container faces: large planes found one after another (each a RANSAC over the patches not
//     yet explained: support = patches within the distance and normal tolerances; the best few
//     hypotheses refitted by least squares on all their inliers). A face needs min_face_patches
//     and a spread of min_face_extent_mm, and at most max_face_behind_share of all patches may lie
//     behind it: a container's inner faces have only what is outside the bin behind them, an
//     object's face in a pile has the floor and half the pile.
//  2. The floor's orientation: the best-supported face that faces the camera (incidence at most
//     floor_max_incidence_deg) and not the image bottom (normal y <= max_floor_normal_y): images
//     are taken upright, so a far wall seen face-on has its normal towards the image bottom. Faces
//     parallel to the floor (a table around the bin, the tops of boxes) give the orientation too.
//  3. Walls: the faces within wall_floor_tolerance_deg of perpendicular to the floor.
//  4. The floor's level: the lowest (floor_quantile) of the patches facing along the floor normal
//     in front of every wall -- nothing real lies below the floor -- refitted when enough patches
//     lie there.
//  5. Found: a floor and at least min_walls walls. Inside: measured points at least margin_mm in
//     front of every wall plane and margin_mm below the rim (the walls' top), so the walls, their
//     rims and whatever lies beyond are out even where a wall was not seen; of those the largest
//     8-connected region, with its holes filled.
//
// Heights may then be measured from the fitted floor plane (height_map.h), which makes an oblique
// camera without a background frame work.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "fge/core/camera.h"
#include "fge/core/image.h"
#include "fge/pipeline/noise.h"

namespace fge::pipeline {

struct ContainerConfig {
  int max_faces = 8;                 // search rounds for container faces
  int min_face_patches = 25;
  double min_face_extent_mm = 60.0;
  double max_face_behind_share = 0.3;
  double max_face_incidence_deg = 85.0;  // a plane seen more edge-on than this is no face
  double normal_tolerance_deg = 35.0;   // a patch belongs to a plane when its normal is within this
  double min_plane_tolerance_mm = 5.0;  // inlier distance: max(this, 4 x the frame's noise sigma)
  double floor_max_incidence_deg = 65.0;
  double max_floor_normal_y = 0.3;
  double wall_floor_tolerance_deg = 35.0;
  double floor_quantile = 0.01;
  int min_floor_patches = 5;
  int min_walls = 2;
  double margin_mm = 8.0;   // the inside keeps this far in front of every wall
  int max_hypotheses = 64;  // plane hypotheses per round (spread evenly over the patches)
  int max_scored = 400;     // patches scoring each hypothesis (spread evenly)
  int refits = 3;           // best hypotheses refitted per round
};

nlohmann::json to_json(const ContainerConfig& c);
void from_json(const nlohmann::json& j, ContainerConfig& c, const std::string& source);
// Throws fge::Error naming the key of the first nonsense value.
void validate(const ContainerConfig& c);

// A plane n . P + d = 0 in the camera frame (mm), n unit and facing the camera (the camera side
// has n . P + d > 0, the camera itself d > 0).
struct Plane {
  Eigen::Vector3d normal{0, 0, -1};
  double offset = 0;
  int patches = 0;  // inlier patches of the final fit
  double signed_distance(const Eigen::Vector3d& p) const { return normal.dot(p) + offset; }
};

struct Container {
  bool floor_found = false;
  bool found = false;   // a floor and at least min_walls walls
  std::string message;  // what was found, or why not
  Plane floor;
  std::vector<Plane> walls;
  std::vector<Plane> faces;  // every container face found (walls, floor-parallel faces)
  double floor_tilt_deg = 0;  // angle between the floor normal and the optical axis
  double rim_height_mm = 0;   // the walls' top above the floor (98th percentile of their patches; 0 = no wall)
};

nlohmann::json to_json(const Container& c);

struct ContainerScratch {
  std::vector<int> pool, hypotheses, scored, inliers, order;
  std::vector<int> support;
  std::vector<std::uint8_t> taken;
  std::vector<float> levels;
  std::vector<float> columns, scored_columns;  // the patches' centres and normals as columns
  std::vector<std::uint8_t> hit;
  // container_inside's planes as z (a x + b y + c) + d at pixel (x, y), the floor first, and per
  // plane its column table a x.
  struct Linear {
    float a, b, c, d;
  };
  std::vector<Linear> inside_planes;
  std::vector<float> inside_columns;
  // The inside's regions (keep_largest_region_filled), as runs of pixels.
  struct Run {
    int y, x0, x1;  // columns [x0, x1]
    int parent;
  };
  std::vector<Run> region_runs, rest_runs;
  std::vector<int> region_rows, rest_rows, area;
  std::vector<std::uint8_t> reaches_border;
};

// Finds the container from `patches` (NoiseScratch::patches: every fully measured patch) given the
// frame's noise sigma (0 = unknown). Throws fge::Error for a nonsense configuration only.
void find_container(const std::vector<SurfacePatch>& patches, double sigma_mm, const ContainerConfig& config,
                    Container& out, ContainerScratch& scratch);
Container find_container(const std::vector<SurfacePatch>& patches, double sigma_mm, const ContainerConfig& config);

// The inside (1) of a found container (step 5 above; the whole image when none was found).
void container_inside(const Image<float>& depth_mm, const CameraIntrinsics& camera, const Container& container,
                      const ContainerConfig& config, Image<std::uint8_t>& inside, ContainerScratch& scratch);
void container_inside(const Image<float>& depth_mm, const CameraIntrinsics& camera, const Container& container,
                      const ContainerConfig& config, Image<std::uint8_t>& inside);

// Step 5's region, in place: of the set pixels of `mask` (each 0 or 1) the largest 8-connected
// region (ties: the one whose first pixel comes first in raster order), with its holes -- the
// 4-connected pieces of the rest that do not reach the image border -- filled; all 0 when no pixel
// is set.
void keep_largest_region_filled(Image<std::uint8_t>& mask, ContainerScratch& scratch);

}  // namespace fge::pipeline
