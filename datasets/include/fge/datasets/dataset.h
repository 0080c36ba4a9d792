#pragma once
// Datasets on disk in BOP layout, written atomically and verified on reading.
//
//   DIR/camera.json                       BOP camera (fx, fy, cx, cy, width, height, depth_scale)
//   DIR/models/obj_000001.ply ...         part models, mm (ASCII PLY)
//   DIR/models/models_info.json           per obj_id: diameter, min_x/y/z, size_x/y/z (mm), name
//   DIR/<split>/000000/scene_camera.json  {"0": {cam_K, depth_scale, cam_R_w2c, cam_t_w2c}}
//   DIR/<split>/000000/scene_gt.json      {"0": [{obj_id, cam_R_m2c (row-major), cam_t_m2c (mm)}, ...]}
//   DIR/<split>/000000/scene_gt_info.json {"0": [{instance_id, bbox_obj, bbox_visib, px_count_all,
//                                          px_count_valid, px_count_visib, visib_fract}, ...]} (bop.h)
//   DIR/<split>/000000/mask/000000_GTID.png       8-bit, 255 = silhouette of gt GTID (rendered alone)
//   DIR/<split>/000000/mask_visib/000000_GTID.png 8-bit, 255 = its visible part (bop19, 15 mm)
//   DIR/<split>/000000/scene_pile.json    world poses and simulation statistics of the pile
//   DIR/<split>/000000/depth/000000.png   16-bit depth, depth_mm = value * depth_scale, 0 = invalid
//   DIR/<split>/000000/instance/000000.png 16-bit instance map: gt index + 1, 65535 = bin, 0 = nothing
//   DIR/manifest.json                     full configuration, seed, versions, size + SHA-256 of every file
//
// Everything is written into DIR.partial and renamed to DIR at the very end (manifest last), so an
// interrupted run never leaves a DIR that looks complete. Inside it, each scene is written into
// <split>/NNNNNN.inflight and renamed to <split>/NNNNNN when whole, and DIR.partial/fge-progress.json
// records the run (configuration, scene count, shard): resume_dataset keeps every whole scene
// after a crash or kill -9 and redoes only those in flight. The output is byte-identical for the
// same configuration whatever the number of threads, shards (after merge_datasets) or interruptions.
//
// Shards: shard I of N holds scenes [I*S/N, (I+1)*S/N) and the shared files (camera, models); its
// manifest says "shard": {index, count, first_scene, end_scene}. Dataset::open refuses a shard.

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "fge/core/camera.h"
#include "fge/core/image.h"
#include "fge/datasets/bop.h"
#include "fge/datasets/config.h"
#include "fge/raycast_sensor/scene.h"

namespace fge::datasets {

struct Shard {
  int index = 0;  // 0 <= index < count
  int count = 1;  // 1 = the whole dataset
};
// "I/N" (whole numbers, 0 <= I < N) -> {I, N}; fge::Error naming "--shard TEXT" otherwise.
Shard parse_shard(const std::string& text);

struct WriteOptions {
  int threads = 1;     // scenes generated in parallel (0 = all hardware threads)
  bool force = false;  // replace an existing dataset at the destination, or start over an unfinished run
  Shard shard;         // write only this shard's scenes
  // Called after each scene (from worker threads, one call at a time); throwing aborts the run.
  std::function<void(int scenes_done, int scenes_total)> progress;
};

struct WriteSummary {
  int scenes = 0;         // scenes in the output (a shard's own)
  int parts = 0;          // parts at rest in all scenes
  int fell_out = 0;       // parts that ended outside the bin and were replaced or dropped
  int unsettled = 0;      // scenes whose last drop wave hit the step limit before coming to rest
  long long steps = 0;    // physics steps in all scenes
  double median_visib_fract = 0;  // over every part of every scene (BOP visib_fract)
  // Medians over the scenes of their pile statistics (pile.h PileStats; scene_pile.json "stats").
  double median_layers_at_centre = 0;
  double median_resting_on_parts = 0;
};

// Generates scenes 0 .. scene_count-1 (or options.shard's block of them) and writes them to
// `directory`. Throws fge::Error when the destination exists (without force, or when it is not an
// fge dataset), when DIR.partial holds an unfinished run (without force), or on any failure; the
// destination is then untouched, and DIR.partial keeps the finished scenes for resume_dataset.
WriteSummary write_dataset(const DatasetConfig& config, int scene_count, const std::string& directory,
                           const WriteOptions& options = {});

// Continues the unfinished run that was writing `directory` (from DIR.partial, with its recorded
// configuration; only options.threads and options.progress apply). Throws fge::Error when there is
// nothing to resume or when another process is writing it.
WriteSummary resume_dataset(const std::string& directory, const WriteOptions& options = {});

// Joins the shards 0..N-1 of one dataset into `directory`, byte-identical to the unsharded run.
// Verifies each shard's files against its manifest first; throws fge::Error naming the shard for
// a missing, doubled or altered shard, or shards of different seeds, configurations or versions.
WriteSummary merge_datasets(const std::string& directory, const std::vector<std::string>& shards, bool force = false);

// An ASCII PLY of a mesh (mm), as BOP's models/ folder holds them.
std::string mesh_to_ply(const sensor::TriangleMesh& mesh);

struct GroundTruthPart {
  int obj_id = 0;       // 1-based model id (models/obj_XXXXXX.ply)
  int instance_id = 0;  // value in the instance map
  Eigen::Isometry3d model_to_camera = Eigen::Isometry3d::Identity();  // mm
  GtInfo info;  // scene_gt_info.json: boxes, pixel counts, visib_fract (bop.h)
};

struct DatasetScene {
  int scene_index = 0;   // position in the dataset (fge: the scene; BOP: the k-th image)
  int bop_scene_id = 0;  // its BOP scene folder and image id (fge: scene_index and 0)
  int bop_im_id = 0;
  CameraIntrinsics camera;
  Eigen::Isometry3d world_to_camera = Eigen::Isometry3d::Identity();  // mm
  Image<float> depth_mm;               // 0 = invalid
  Image<std::uint16_t> instance_id;    // 0 = nothing, kBinInstanceId = bin, else a part
  std::vector<GroundTruthPart> parts;
};

// A dataset opened for reading.
class Dataset {
 public:
  // Reads DIR/manifest.json and checks every file it lists (present, same size, same SHA-256
  // unless verify_hashes is false). Throws fge::Error naming the first missing, truncated or
  // altered file.
  static Dataset open(const std::string& directory, bool verify_hashes = true);
  // A BOP dataset made elsewhere (bop_toolkit layout, no manifest): every image of every scene
  // folder of `split` (empty: the one split folder with scenes in it), in scene then image order.
  // Per image: cam_K and depth_scale from scene_camera.json (depth_scale 1 when absent), the size
  // from the 16-bit depth PNG, scene_gt.json and scene_gt_info.json when present (instance ids
  // are gt index + 1). DIR/camera.json is optional. Throws fge::Error naming the bad file, and for
  // an unfinished fge run.
  static Dataset open_bop(const std::string& directory, const std::string& split = "");

  const std::string& directory() const { return directory_; }
  int scene_count() const { return scene_count_; }  // scenes (fge) or images (BOP)
  const std::string& split() const { return split_; }
  const CameraIntrinsics& camera() const { return camera_; }
  const nlohmann::json& manifest() const { return manifest_; }
  // The configuration that generated the dataset (from the manifest); throws for a foreign BOP one.
  DatasetConfig config() const;
  bool made_by_fge() const { return fge_; }
  // (BOP scene id, image id) of scene index k (fge: (k, 0)); k must be in [0, scene_count()).
  std::pair<int, int> image_id(int k) const { return fge_ ? std::pair<int, int>(k, 0) : images_.at(k); }

  // Throws fge::Error naming the file for a missing, unreadable or inconsistent file.
  DatasetScene load_scene(int scene_index) const;

 private:
  std::string directory_;
  nlohmann::json manifest_;
  int scene_count_ = 0;
  std::string split_;
  CameraIntrinsics camera_;
  bool fge_ = true;
  std::vector<std::pair<int, int>> images_;  // open_bop: (BOP scene id, image id) of scene k
};

// Throws fge::Error naming the first bad file; returns the number of files checked.
int verify_dataset(const std::string& directory);

}  // namespace fge::datasets
