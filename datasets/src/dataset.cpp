#include "fge/datasets/dataset.h"

#include <algorithm>
#include <charconv>
#include <system_error>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <LinearMath/btScalar.h>
#include <opencv2/core.hpp>
#include <opencv2/core/version.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fge/core/depth_codec.h"
#include "fge/core/error.h"
#include "fge/core/files.h"
#include "fge/core/json.h"
#include "fge/core/parallel.h"
#include "fge/core/png.h"
#include "fge/core/stats.h"
#include "fge/datasets/bop.h"
#include "fge/datasets/generate.h"
#include "fge/datasets/sha256.h"

#ifndef FGE_VERSION_STRING
#define FGE_VERSION_STRING "unknown"
#endif

namespace fge::datasets {
namespace fs = std::filesystem;
namespace {

constexpr const char* kFormat = "fge-dataset-bop/2";  // 2: full BOP gt_info and masks
constexpr const char* kManifest = "manifest.json";
constexpr const char* kProgress = "fge-progress.json";  // in DIR.partial while a run is unfinished
constexpr const char* kInflight = ".inflight";          // a scene folder being written


std::string six_digits(int i) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", i);
  return buf;
}

std::string scene_folder(const std::string& split, int scene) { return split + "/" + six_digits(scene); }

// Writes `bytes` to `path` (core/files.h), creating its folder.
void write_file(const fs::path& path, const std::string& bytes) {
  fge::create_directories(path.parent_path().string());
  fge::write_file(path.string(), bytes);
}

std::string json_text(const nlohmann::json& j) { return j.dump(2) + "\n"; }

// PNG bytes of a map or mask: a BOP mask (0/255, mostly empty) gains nothing from libpng's
// adaptive filter search, which took ~3 ms of the ~3.5 ms per 640 x 480 mask (60 masks in a
// 30-part scene); depth and instance maps keep it (it shrinks them).
std::string png_bytes(const cv::Mat& image, const std::string& what) {
  return png::encode(png::view_of(image), what, image.depth() == CV_8U ? png::Filter::none : png::Filter::adaptive);
}

nlohmann::json rotation_row_major(const Eigen::Matrix3d& R) {
  nlohmann::json a = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.push_back(R(r, c));
  return a;
}

nlohmann::json vector_json(const Eigen::Vector3d& t) { return {t.x(), t.y(), t.z()}; }

std::string number_text(float v) {
  char buf[32];
  const auto result = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, result.ptr);
}

nlohmann::json models_info(const DatasetConfig& config, const std::vector<Part>& models) {
  nlohmann::json info = nlohmann::json::object();
  for (std::size_t i = 0; i < models.size(); ++i) {
    const auto& mesh = models[i].mesh;
    const Eigen::Vector3f lo = mesh_min(mesh), hi = mesh_max(mesh);
    double diameter = 0;  // largest distance between two vertices
    for (std::size_t a = 0; a < mesh.vertices.size(); ++a)
      for (std::size_t b = a + 1; b < mesh.vertices.size(); ++b)
        diameter = std::max(diameter, double((mesh.vertices[a] - mesh.vertices[b]).norm()));
    info[std::to_string(i + 1)] = {{"diameter", diameter}, {"min_x", lo.x()}, {"min_y", lo.y()}, {"min_z", lo.z()},
                                   {"size_x", hi.x() - lo.x()}, {"size_y", hi.y() - lo.y()}, {"size_z", hi.z() - lo.z()},
                                   {"name", mesh.name}};
    // The dimensions actually used (defaults filled in, jitter applied), for the record.
    if (config.pile.parts[i].kind != "stl")
      info[std::to_string(i + 1)]["dimensions_mm"] =
          resolved_dimensions(config.pile.parts[i], derive_key(config.seed, kModelStream + i));
    else  // the CAD file lives outside the dataset: record which bytes were used
      info[std::to_string(i + 1)]["source_sha256"] = sha256_file(config.pile.parts[i].stl_path);
  }
  return info;
}

nlohmann::json gt_info_json(const GtInfo& info, int instance_id) {
  auto box = [](const std::array<int, 4>& b) { return nlohmann::json{b[0], b[1], b[2], b[3]}; };
  return {{"instance_id", instance_id}, {"bbox_obj", box(info.bbox_obj)}, {"bbox_visib", box(info.bbox_visib)},
          {"px_count_all", info.px_count_all}, {"px_count_valid", info.px_count_valid},
          {"px_count_visib", info.px_count_visib}, {"visib_fract", info.visib_fract}};
}

cv::Mat mask_mat(const Image<std::uint8_t>& mask) {
  return cv::Mat(mask.height(), mask.width(), CV_8UC1, const_cast<std::uint8_t*>(mask.data())).clone();
}

// Writes scene `scene_index` into the folder `dir`.
void write_scene(const DatasetConfig& config, const std::vector<Part>& models, int scene_index, const fs::path& dir,
                 int sensor_threads) {
  GenerateOptions options;
  options.sensor_threads = sensor_threads;
  const GeneratedScene g = generate_scene(config, models, scene_index, options);
  const sensor::Frame& frame = g.frame;
  const CameraIntrinsics& cam = frame.camera;
  const Eigen::Isometry3d world_to_camera = frame.camera_pose.inverse();

  // Depth and instance map.
  Image<std::uint16_t> encoded = encode_depth16(frame.depth_mm, cam.depth_scale, &frame.valid);
  const cv::Mat depth(cam.height, cam.width, CV_16UC1, encoded.data());
  cv::Mat instances(cam.height, cam.width, CV_16UC1);
  Image<float> stored_depth(cam.width, cam.height);  // what a reader of depth/ gets back, mm
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      instances.at<std::uint16_t>(y, x) = frame.instance_id(x, y);
      stored_depth(x, y) = static_cast<float>(decode_depth16(encoded(x, y), cam.depth_scale));
    }
  write_file(dir / "depth/000000.png", png_bytes(depth, (dir / "depth").string()));
  write_file(dir / "instance/000000.png", png_bytes(instances, (dir / "instance").string()));

  const nlohmann::json cam_K = {cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0};
  nlohmann::json scene_camera = {{"0", {{"cam_K", cam_K}, {"depth_scale", cam.depth_scale},
                                        {"cam_R_w2c", rotation_row_major(world_to_camera.linear())},
                                        {"cam_t_w2c", vector_json(world_to_camera.translation())},
                                        {"width", cam.width}, {"height", cam.height}}}};
  nlohmann::json gt = nlohmann::json::array(), gt_info = nlohmann::json::array(), pile_parts = nlohmann::json::array();
  std::vector<double> visib_fracts;
  for (std::size_t i = 0; i < g.pile.parts.size(); ++i) {
    const auto& part = g.pile.parts[i];
    const Eigen::Isometry3d& m2c = g.model_to_camera[i];
    gt.push_back({{"obj_id", part.model + 1}, {"cam_R_m2c", rotation_row_major(m2c.linear())},
                  {"cam_t_m2c", vector_json(m2c.translation())}});
    const GtAnnotation a = calc_gt_annotation(models[part.model].mesh, m2c, cam, stored_depth);
    gt_info.push_back(gt_info_json(a.info, static_cast<int>(i) + 1));
    visib_fracts.push_back(a.info.visib_fract);
    const std::string name = "000000_" + six_digits(static_cast<int>(i)) + ".png";
    write_file(dir / "mask" / name, png_bytes(mask_mat(a.mask), (dir / "mask" / name).string()));
    write_file(dir / "mask_visib" / name, png_bytes(mask_mat(a.mask_visib), (dir / "mask_visib" / name).string()));
    const Eigen::Isometry3d world = part.pose.cast<double>();
    pile_parts.push_back({{"obj_id", part.model + 1}, {"drop_index", part.drop_index},
                          {"R_m2w", rotation_row_major(world.linear())}, {"t_m2w", vector_json(world.translation())},
                          {"linear_speed_mm_s", part.linear_speed_mm_s}, {"angular_speed_rad_s", part.angular_speed_rad_s}});
  }
  const nlohmann::json pile = {{"scene_key", g.scene_key}, {"dropped", g.pile.dropped}, {"fell_out", g.pile.fell_out},
                               {"steps", g.pile.steps}, {"settled", g.pile.settled}, {"parts", pile_parts},
                               {"bin_instance_id", kBinInstanceId}, {"stats", to_json(g.pile.stats)},
                               {"median_visib_fract", visib_fracts.empty() ? 0.0 : median(visib_fracts)}};
  write_file(dir / "scene_camera.json", json_text(scene_camera));
  write_file(dir / "scene_gt.json", json_text({{"0", gt}}));
  write_file(dir / "scene_gt_info.json", json_text({{"0", gt_info}}));
  write_file(dir / "scene_pile.json", json_text(pile));
}

// Refuses to replace anything but an fge dataset (or an empty folder), even with force.
void check_destination(const fs::path& dir, bool force) {
  if (!fs::exists(dir)) return;
  if (!force) throw Error(dir.string(), "already exists (pass --force to replace it)");
  if (fs::is_directory(dir) && (fs::is_empty(dir) || fs::exists(dir / kManifest))) return;
  throw Error(dir.string(), "exists and is not an fge dataset (no manifest.json); not replacing it even with --force");
}

const nlohmann::json& member(const nlohmann::json& j, const char* key, const std::string& file) {
  if (!j.is_object() || !j.contains(key)) throw Error(file, std::string("missing \"") + key + "\"");
  return j.at(key);
}

nlohmann::json read_json(const fs::path& path) {
  if (!fs::exists(path)) throw Error(path.string(), "missing");
  return json::read_file(path.string());
}

Eigen::Matrix3d rotation_from_json(const nlohmann::json& a, const std::string& file, const std::string& key) {
  const std::vector<double> v = json::to_numbers(a, file, key, 9);
  Eigen::Matrix3d R;
  for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = v[i];
  // Poses come from single-precision physics, so a real rotation is orthonormal to about 1e-7.
  if (!((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-4) || !(R.determinant() > 0))
    throw Error(json::describe(file, key), "is not a rotation matrix (row-major, orthonormal, determinant 1)");
  return R;
}

// The same rule as DatasetConfig::validate: the split is one plain folder inside the dataset.
void check_split(const std::string& split, const std::string& where) {
  if (split.empty() || split.find('/') != std::string::npos || split.find('\\') != std::string::npos ||
      split == "." || split == ".." || split == "models")
    throw Error(where, "must be a plain folder name other than \"models\", got \"" + split + "\"");
}

Eigen::Vector3d vector_from_json(const nlohmann::json& a, const std::string& file, const std::string& key) {
  const std::vector<double> v = json::to_numbers(a, file, key, 3);
  return {v[0], v[1], v[2]};
}

std::array<int, 4> box_from_json(const nlohmann::json& a, const std::string& file, const std::string& key) {
  const std::vector<double> v = json::to_numbers(a, file, key, 4);
  std::array<int, 4> box;
  for (int i = 0; i < 4; ++i) {
    if (v[i] != std::floor(v[i]) || std::abs(v[i]) > 1e9) throw Error(file, key + ": must hold whole numbers");
    box[i] = static_cast<int>(v[i]);
  }
  return box;
}

GtInfo gt_info_from_json(const nlohmann::json& j, const std::string& file, const std::string& at) {
  GtInfo info;
  info.bbox_obj = box_from_json(member(j, "bbox_obj", file), file, at + ".bbox_obj");
  info.bbox_visib = box_from_json(member(j, "bbox_visib", file), file, at + ".bbox_visib");
  info.px_count_all = json::to_int(member(j, "px_count_all", file), file, at + ".px_count_all");
  info.px_count_valid = json::to_int(member(j, "px_count_valid", file), file, at + ".px_count_valid");
  info.px_count_visib = json::to_int(member(j, "px_count_visib", file), file, at + ".px_count_visib");
  info.visib_fract = json::to_number(member(j, "visib_fract", file), file, at + ".visib_fract");
  for (const auto& [key, count] : {std::pair<const char*, int>{"px_count_all", info.px_count_all},
                                   {"px_count_valid", info.px_count_valid}, {"px_count_visib", info.px_count_visib}})
    if (count < 0) throw Error(json::describe(file, at + "." + key), "must not be negative");
  if (info.px_count_visib > info.px_count_all)
    throw Error(json::describe(file, at + ".px_count_visib"), "exceeds px_count_all");
  if (!(info.visib_fract >= 0 && info.visib_fract <= 1))
    throw Error(json::describe(file, at + ".visib_fract"), "must lie in [0, 1]");
  return info;
}

cv::Mat read_png16(const fs::path& path, const CameraIntrinsics& cam) {
  if (!fs::exists(path)) throw Error(path.string(), "missing");
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (image.empty()) throw Error(path.string(), "unreadable or truncated PNG");
  if (image.type() != CV_16UC1) throw Error(path.string(), "expected a 16-bit single-channel PNG");
  if ((cam.width > 0 || cam.height > 0) && (image.cols != cam.width || image.rows != cam.height))
    throw Error(path.string(), "size " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                                   " differs from the camera's " + std::to_string(cam.width) + "x" +
                                   std::to_string(cam.height));
  return image;
}

// ---- Writing: scenes, resumable runs, shards, merging -------------------------------------------

// The scenes of shard `index` of `count`: a contiguous block, [first, end).
struct SceneRange {
  int first = 0, end = 0;
};
SceneRange shard_range(int scenes, const Shard& shard) {
  return {static_cast<int>(static_cast<long long>(shard.index) * scenes / shard.count),
          static_cast<int>(static_cast<long long>(shard.index + 1) * scenes / shard.count)};
}

std::string shard_text(const Shard& shard) { return std::to_string(shard.index) + "/" + std::to_string(shard.count); }

void validate_plan(int scenes, const Shard& shard) {
  if (scenes < 1) throw Error("scenes", "must be at least 1, got " + std::to_string(scenes));
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count)
    throw Error("shard " + shard_text(shard), "must be I/N with 0 <= I < N");
  if (shard.count > scenes)
    throw Error("shard " + shard_text(shard), "more shards (" + std::to_string(shard.count) + ") than scenes (" +
                                                  std::to_string(scenes) + ")");
}

fs::path destination(const std::string& directory) {
  if (directory.empty()) throw Error("out", "no output directory given");
  const fs::path dir = fs::path(directory).lexically_normal();
  return dir.filename().empty() ? dir.parent_path() : dir;
}

fs::path partial_of(const fs::path& final_dir) { return final_dir.string() + ".partial"; }

// Writes a small file whole or not at all (temporary name, then rename).
void write_file_atomically(const fs::path& path, const std::string& bytes) {
  const fs::path temporary = path.string() + ".tmp";
  write_file(temporary, bytes);
  fs::rename(temporary, path);
}

// Holds an exclusive lock on DIR.partial's progress record while a run writes into it, so two
// runs never write the same folder; released by the kernel however the process ends.
class ProgressLock {
 public:
  explicit ProgressLock(const fs::path& record) {
    fd_ = ::open(record.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) throw Error(record.string(), "cannot open");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      throw Error(record.parent_path().string(), "another fge gen is writing into it right now");
    }
  }
  ~ProgressLock() { ::close(fd_); }
  ProgressLock(const ProgressLock&) = delete;
  ProgressLock& operator=(const ProgressLock&) = delete;

 private:
  int fd_ = -1;
};

nlohmann::json shard_json(const Shard& shard, int scenes) {
  const SceneRange r = shard_range(scenes, shard);
  return {{"index", shard.index}, {"count", shard.count}, {"first_scene", r.first}, {"end_scene", r.end}};
}

// The manifest of the dataset (or shard) in `root`, from the files on disk: every file but the
// progress record, with size and SHA-256, and the summary from the scenes' scene_pile.json.
nlohmann::json build_manifest(const fs::path& root, const DatasetConfig& config, int scenes, const Shard& shard,
                              WriteSummary& summary) {
  const SceneRange range = shard_range(scenes, shard);
  summary = {};
  summary.scenes = range.end - range.first;
  std::vector<double> visib_fracts, layers, resting;
  for (int k = range.first; k < range.end; ++k) {
    const fs::path info_file = root / scene_folder(config.split, k) / "scene_gt_info.json";
    const nlohmann::json info = read_json(info_file);
    for (const auto& part : member(info, "0", info_file.string()))
      visib_fracts.push_back(json::to_number(member(part, "visib_fract", info_file.string()), info_file.string(), "visib_fract"));
    const fs::path pile_file = root / scene_folder(config.split, k) / "scene_pile.json";
    const nlohmann::json pile = read_json(pile_file);
    const std::string file = pile_file.string();
    summary.parts += static_cast<int>(member(pile, "parts", file).size());
    summary.fell_out += json::to_int(member(pile, "fell_out", file), file, "fell_out");
    summary.steps += json::to_integer(member(pile, "steps", file), file, "steps");
    summary.unsettled += json::to_bool(member(pile, "settled", file), file, "settled") ? 0 : 1;
    const nlohmann::json& stats = member(pile, "stats", file);
    layers.push_back(json::to_number(member(stats, "layers_at_centre", file), file, "stats.layers_at_centre"));
    resting.push_back(json::to_number(member(stats, "resting_on_parts", file), file, "stats.resting_on_parts"));
  }
  summary.median_visib_fract = visib_fracts.empty() ? 0.0 : median(visib_fracts);
  summary.median_layers_at_centre = layers.empty() ? 0.0 : median(layers);
  summary.median_resting_on_parts = resting.empty() ? 0.0 : median(resting);
  std::vector<std::string> paths;
  for (const auto& entry : fs::recursive_directory_iterator(root))
    if (entry.is_regular_file()) {
      const std::string relative = fs::relative(entry.path(), root).generic_string();
      if (relative != kProgress && relative != kManifest) paths.push_back(relative);
    }
  std::sort(paths.begin(), paths.end());
  nlohmann::json file_list = nlohmann::json::object();
  for (const auto& p : paths)
    file_list[p] = {{"bytes", fs::file_size(root / p)}, {"sha256", sha256_file((root / p).string())}};
  nlohmann::json manifest = {
      {"format", kFormat},
      {"complete", true},
      {"scenes", scenes},
      {"split", config.split},
      {"seed", config.seed},
      {"config", to_json(config)},
      {"versions", {{"fge", FGE_VERSION_STRING}, {"bullet", BT_BULLET_VERSION}, {"opencv", CV_VERSION}}},
      {"summary", {{"parts", summary.parts}, {"fell_out", summary.fell_out}, {"unsettled_scenes", summary.unsettled},
                   {"physics_steps", summary.steps}, {"median_visib_fract", summary.median_visib_fract},
                   {"median_layers_at_centre", summary.median_layers_at_centre},
                   {"median_resting_on_parts", summary.median_resting_on_parts}}},
      {"files", file_list}};
  if (shard.count > 1) manifest["shard"] = shard_json(shard, scenes);
  return manifest;
}

// Puts the finished folder `partial` at `final_dir` (replacing an fge dataset there with force).
void publish(const fs::path& partial, const fs::path& final_dir, bool force) {
  std::error_code ec;
  if (fs::exists(final_dir)) {
    check_destination(final_dir, force);  // re-check: it may have appeared meanwhile
    const fs::path replaced = final_dir.string() + ".replaced";
    fs::remove_all(replaced, ec);
    fs::rename(final_dir, replaced);
    fs::rename(partial, final_dir);
    fs::remove_all(replaced, ec);
  } else {
    fs::rename(partial, final_dir);
  }
}

// The scene folders of `split` in `partial`: complete ones (their final name) are kept, in-flight
// ones (killed while being written) removed. Anything else there is an error.
std::vector<bool> complete_scenes(const fs::path& partial, const std::string& split, int scenes, SceneRange range) {
  std::vector<bool> done(scenes, false);
  const fs::path folder = partial / split;
  if (!fs::exists(folder)) return done;
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (name.ends_with(kInflight)) {
      fs::remove_all(entry.path());
      continue;
    }
    int k = -1;
    const auto parsed = std::from_chars(name.data(), name.data() + name.size(), k);
    if (name.size() != 6 || parsed.ec != std::errc() || parsed.ptr != name.data() + name.size() || k < range.first ||
        k >= range.end || !entry.is_directory())
      throw Error(entry.path().string(), "does not belong to this run (scenes " + std::to_string(range.first) + ".." +
                                             std::to_string(range.end - 1) + ")");
    done[k] = true;
  }
  return done;
}

// Generates the missing scenes of the run recorded in `partial`, then publishes it.
WriteSummary run_generation(const DatasetConfig& config, int scenes, const Shard& shard, const fs::path& partial,
                            const fs::path& final_dir, const WriteOptions& options) {
  ProgressLock lock(partial / kProgress);
  const SceneRange range = shard_range(scenes, shard);
  // Shared files: cheap and deterministic, so (re)written by every run.
  const std::vector<Part> models = make_models(config);
  write_file_atomically(partial / "camera.json", json_text(to_json(config.sensor.camera)));
  fs::create_directories(partial / "models");
  for (std::size_t i = 0; i < models.size(); ++i)
    write_file_atomically(partial / ("models/obj_" + six_digits(static_cast<int>(i) + 1) + ".ply"), mesh_to_ply(models[i].mesh));
  write_file_atomically(partial / "models/models_info.json", json_text(models_info(config, models)));

  const std::vector<bool> done = complete_scenes(partial, config.split, scenes, range);
  std::vector<int> pending;
  for (int k = range.first; k < range.end; ++k)
    if (!done[k]) pending.push_back(k);
  const int total = range.end - range.first;
  int finished = total - static_cast<int>(pending.size());
  if (!pending.empty()) {
    const int threads = std::min(resolve_threads(options.threads), static_cast<int>(pending.size()));
    // One render per worker at a time: with several workers each render runs single-threaded.
    const int sensor_threads = threads > 1 ? 1 : 0;
    std::mutex progress_lock;
    parallel_for(static_cast<int>(pending.size()), threads, [&](int i, int) {
      const int k = pending[i];
      const fs::path complete = partial / scene_folder(config.split, k);
      const fs::path inflight = complete.string() + kInflight;
      fs::remove_all(inflight);
      write_scene(config, models, k, inflight, sensor_threads);
      fs::rename(inflight, complete);  // atomic: a scene folder under its own name is whole
      std::lock_guard<std::mutex> guard(progress_lock);
      ++finished;
      if (options.progress) options.progress(finished, total);
    });
  }
  WriteSummary summary;
  const nlohmann::json manifest = build_manifest(partial, config, scenes, shard, summary);
  write_file_atomically(partial / kManifest, json_text(manifest));  // last: its presence marks completeness
  fs::remove(partial / kProgress);
  publish(partial, final_dir, options.force);
  return summary;
}

template <class F>
auto with_filesystem_errors(F&& f) {
  try {
    return f();
  } catch (const fs::filesystem_error& e) {
    throw Error(e.path1().string(), e.code().message());
  }
}

// Checks every file the manifest of `root` lists: present, same size, same SHA-256 (if asked).
void verify_listed_files(const fs::path& root, const nlohmann::json& manifest, bool verify_hashes) {
  const std::string mfile = (root / kManifest).string();
  const nlohmann::json& listed = member(manifest, "files", mfile);
  if (!listed.is_object()) throw Error(mfile, "files: must be an object of path -> {bytes, sha256}");
  for (const auto& [path, entry] : listed.items()) {
    const fs::path relative = fs::path(path).lexically_normal();
    if (relative.is_absolute() || relative.empty() || *relative.begin() == "..")
      throw Error(mfile, "lists a file outside the dataset: " + path);
    const fs::path file = root / relative;
    // A folder listed as a file would make file_size throw a std::filesystem error.
    if (!fs::is_regular_file(file)) throw Error(file.string(), "missing (listed in manifest.json)");
    const auto bytes = fs::file_size(file);
    const auto expected = json::to_unsigned(member(entry, "bytes", mfile), mfile, "files." + path + ".bytes");
    if (bytes != expected)
      throw Error(file.string(), (bytes < expected ? "truncated: " : "has extra bytes: ") + std::to_string(bytes) +
                                     " bytes, manifest.json says " + std::to_string(expected));
    if (verify_hashes && sha256_file(file.string()) != json::to_string(member(entry, "sha256", mfile), mfile, "files." + path + ".sha256"))
      throw Error(file.string(), "content differs from its SHA-256 in manifest.json (corrupted or edited)");
  }
}

// Reads and checks DIR/manifest.json: our format, marked complete.
nlohmann::json read_manifest(const fs::path& root) {
  if (!fs::is_directory(root)) throw Error(root.string(), "not a directory");
  const fs::path manifest_path = root / kManifest;
  if (!fs::exists(manifest_path)) {
    const bool unfinished = fs::exists(root / kProgress) || root.string().ends_with(".partial");
    throw Error(manifest_path.string(), unfinished ? "missing: an unfinished run (resume it with fge gen --resume)"
                                                   : "missing: not a complete fge dataset (an interrupted run leaves no manifest)");
  }
  nlohmann::json manifest = read_json(manifest_path);
  const std::string mfile = manifest_path.string();
  if (member(manifest, "format", mfile) != kFormat) throw Error(mfile, "unknown format (expected " + std::string(kFormat) + ")");
  if (member(manifest, "complete", mfile) != true) throw Error(mfile, "dataset is marked incomplete");
  return manifest;
}

// The first key path where two JSON values differ ("" when equal).
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b, const std::string& path = "") {
  if (a == b) return "";
  if (a.is_object() && b.is_object()) {
    for (const auto& [key, value] : a.items()) {
      if (!b.contains(key)) return json::join_path(path, key);
      const std::string d = first_difference(value, b.at(key), json::join_path(path, key));
      if (!d.empty()) return d;
    }
    for (const auto& [key, value] : b.items())
      if (!a.contains(key)) return json::join_path(path, key);
  }
  return path.empty() ? std::string("(top level)") : path;
}

}  // namespace

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  auto number = [&](const std::string& part) {
    if (part.empty() || part.size() > 7 || part.find_first_not_of("0123456789") != std::string::npos)
      throw Error("--shard " + text, "must be I/N with whole numbers, 0 <= I < N (e.g. 0/4)");
    return std::stoi(part);
  };
  if (slash == std::string::npos) number("");
  const Shard shard{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  if (shard.count < 1 || shard.index >= shard.count)
    throw Error("--shard " + text, "must be I/N with 0 <= I < N (e.g. 0/4)");
  return shard;
}

std::string mesh_to_ply(const sensor::TriangleMesh& mesh) {
  std::string out = "ply\nformat ascii 1.0\ncomment fge procedural part " + mesh.name + ", mm\n";
  out += "element vertex " + std::to_string(mesh.vertices.size()) + "\nproperty float x\nproperty float y\nproperty float z\n";
  out += "element face " + std::to_string(mesh.triangles.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : mesh.vertices) out += number_text(v.x()) + " " + number_text(v.y()) + " " + number_text(v.z()) + "\n";
  for (const auto& t : mesh.triangles)
    out += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
  return out;
}

WriteSummary write_dataset(const DatasetConfig& config, int scene_count, const std::string& directory,
                           const WriteOptions& options) {
  config.validate("config");
  validate_plan(scene_count, options.shard);
  const fs::path final_dir = destination(directory);
  return with_filesystem_errors([&] {
    check_destination(final_dir, options.force);
    const fs::path partial = partial_of(final_dir);
    if (fs::exists(partial)) {
      if (!options.force)
        throw Error(partial.string(), "holds an unfinished run: continue it with --resume " + final_dir.string() +
                                          ", or pass --force to start over");
      fs::remove_all(partial);
    }
    // DIR.partial appears with its record in it (a folder renamed into place), so a run killed at
    // any moment leaves either nothing or a resumable DIR.partial.
    const fs::path staging = partial.string() + ".new";
    fs::remove_all(staging);
    const nlohmann::json record = {{"format", kFormat},
                                   {"scenes", scene_count},
                                   {"shard", {{"index", options.shard.index}, {"count", options.shard.count}}},
                                   {"config", to_json(config)}};
    write_file(staging / kProgress, json_text(record));
    fs::rename(staging, partial);
    return run_generation(config, scene_count, options.shard, partial, final_dir, options);
  });
}

WriteSummary resume_dataset(const std::string& directory, const WriteOptions& options) {
  const fs::path final_dir = destination(directory);
  return with_filesystem_errors([&] {
    const fs::path partial = partial_of(final_dir);
    const fs::path record_path = partial / kProgress;
    if (!fs::exists(record_path)) {
      if (fs::exists(final_dir / kManifest)) throw Error(final_dir.string(), "is complete: nothing to resume");
      throw Error(final_dir.string(), "nothing to resume (no " + record_path.string() + ")");
    }
    const nlohmann::json record = read_json(record_path);
    const std::string file = record_path.string();
    if (member(record, "format", file) != kFormat) throw Error(file, "written by another fge version (format differs)");
    const DatasetConfig config = dataset_config_from_json(member(record, "config", file), file, "config");
    const int scenes = json::to_int(member(record, "scenes", file), file, "scenes");
    const nlohmann::json& s = member(record, "shard", file);
    const Shard shard{json::to_int(member(s, "index", file), file, "shard.index"),
                      json::to_int(member(s, "count", file), file, "shard.count")};
    validate_plan(scenes, shard);
    WriteOptions resumed = options;
    resumed.force = false;  // the destination was checked when the run began
    return run_generation(config, scenes, shard, partial, final_dir, resumed);
  });
}

WriteSummary merge_datasets(const std::string& directory, const std::vector<std::string>& shard_dirs, bool force) {
  if (shard_dirs.empty()) throw Error("merge", "no shards given");
  const fs::path final_dir = destination(directory);
  return with_filesystem_errors([&] {
    struct ShardIn {
      fs::path root;
      nlohmann::json manifest;
      Shard shard;
    };
    std::vector<ShardIn> shards;
    for (const auto& d : shard_dirs) {
      ShardIn in{fs::path(d), read_manifest(fs::path(d)), {}};
      const std::string mfile = (in.root / kManifest).string();
      if (!in.manifest.contains("shard"))
        throw Error(d, "is a whole dataset, not a shard (made without --shard)");
      const nlohmann::json& s = in.manifest.at("shard");
      in.shard = {json::to_int(member(s, "index", mfile), mfile, "shard.index"),
                  json::to_int(member(s, "count", mfile), mfile, "shard.count")};
      verify_listed_files(in.root, in.manifest, true);
      shards.push_back(std::move(in));
    }
    const ShardIn& first = shards.front();
    const int scenes = json::to_int(member(first.manifest, "scenes", first.root.string()), first.root.string(), "scenes");
    const int count = first.shard.count;
    std::vector<const ShardIn*> by_index(count, nullptr);
    for (const ShardIn& in : shards) {
      const std::string name = in.root.string();
      if (in.manifest.at("seed") != first.manifest.at("seed"))
        throw Error(name, "seed " + in.manifest.at("seed").dump() + " differs from " + first.root.string() + "'s " +
                              first.manifest.at("seed").dump() + ": shards of different datasets");
      const std::string differs = first_difference(first.manifest.at("config"), in.manifest.at("config"));
      if (!differs.empty())
        throw Error(name, "configuration differs from " + first.root.string() + "'s at config." + differs +
                              ": shards of different datasets");
      if (in.manifest.at("versions") != first.manifest.at("versions"))
        throw Error(name, "made by other versions (" + in.manifest.at("versions").dump() + ") than " +
                              first.root.string() + " (" + first.manifest.at("versions").dump() + ")");
      if (in.manifest.at("scenes") != first.manifest.at("scenes") || in.shard.count != count)
        throw Error(name, "is shard " + shard_text(in.shard) + " of " + in.manifest.at("scenes").dump() + " scenes, " +
                              first.root.string() + " shard " + shard_text(first.shard) + " of " + std::to_string(scenes));
      validate_plan(scenes, in.shard);
      if (by_index[in.shard.index])
        throw Error(name, "overlaps " + by_index[in.shard.index]->root.string() + ": both are shard " + shard_text(in.shard));
      by_index[in.shard.index] = &in;
    }
    for (int i = 0; i < count; ++i)
      if (!by_index[i]) {
        const SceneRange r = shard_range(scenes, Shard{i, count});
        throw Error("merge", "shard " + shard_text(Shard{i, count}) + " (scenes " + std::to_string(r.first) + ".." +
                                 std::to_string(r.end - 1) + ") is missing");
      }
    const DatasetConfig config =
        dataset_config_from_json(first.manifest.at("config"), (first.root / kManifest).string(), "config");
    const std::string scene_prefix = config.split + "/";

    check_destination(final_dir, force);
    const fs::path partial = partial_of(final_dir);
    if (fs::exists(partial)) {
      if (!force) throw Error(partial.string(), "exists (an unfinished run or merge): pass --force to replace it");
      fs::remove_all(partial);
    }
    fs::create_directories(partial);
    std::error_code ec;
    try {
      for (const ShardIn* in : by_index) {
        const SceneRange r = shard_range(scenes, in->shard);
        for (const auto& [path, entry] : in->manifest.at("files").items()) {
          if (path.starts_with(scene_prefix)) {
            int k = -1;
            std::from_chars(path.data() + scene_prefix.size(), path.data() + path.size(), k);
            if (k < r.first || k >= r.end)
              throw Error(in->root.string(), "holds " + path + ", outside its scenes " + std::to_string(r.first) + ".." +
                                                 std::to_string(r.end - 1));
          } else if (in != by_index.front()) {  // shared files: the same bytes in every shard
            const auto& mine = by_index.front()->manifest.at("files");
            if (!mine.contains(path) || mine.at(path).at("sha256") != entry.at("sha256"))
              throw Error((in->root / path).string(), "differs from " + (by_index.front()->root / path).string());
            continue;
          }
          fs::create_directories((partial / path).parent_path());
          fs::copy_file(in->root / path, partial / path);
        }
      }
      WriteSummary summary;
      const nlohmann::json manifest = build_manifest(partial, config, scenes, Shard{}, summary);
      write_file_atomically(partial / kManifest, json_text(manifest));
      publish(partial, final_dir, force);
      return summary;
    } catch (...) {
      fs::remove_all(partial, ec);  // a merge is quick to redo; never leave a half-merged folder
      throw;
    }
  });
}

Dataset Dataset::open(const std::string& directory, bool verify_hashes) {
  Dataset d;
  d.directory_ = directory;
  const fs::path root(directory);
  d.manifest_ = with_filesystem_errors([&] { return read_manifest(root); });
  const std::string mfile = (root / kManifest).string();
  if (d.manifest_.contains("shard")) {
    const auto& s = d.manifest_.at("shard");
    throw Error(directory, "is shard " + s.value("index", nlohmann::json()).dump() + "/" + s.value("count", nlohmann::json()).dump() +
                               " of a dataset, not a whole one: merge the shards with fge merge");
  }
  d.scene_count_ = json::to_int(member(d.manifest_, "scenes", mfile), mfile, "scenes");
  if (d.scene_count_ < 0) throw Error(mfile, "scenes: must not be negative");
  d.split_ = json::to_string(member(d.manifest_, "split", mfile), mfile, "split");
  check_split(d.split_, json::describe(mfile, "split"));
  with_filesystem_errors([&] {
    verify_listed_files(root, d.manifest_, verify_hashes);
    return 0;
  });
  const fs::path camera_path = root / "camera.json";
  d.camera_ = camera_from_json(read_json(camera_path), camera_path.string());
  // fge gen writes the frames' size; without it camera() would claim a 0 x 0 camera for frames
  // of another size (found by fuzz_dataset_camera: a camera.json of fx, fy, cx and cy only).
  if (d.camera_.width <= 0) throw Error(json::describe(camera_path.string(), "width"), "missing: fge gen writes the frames' width");
  if (d.camera_.height <= 0) throw Error(json::describe(camera_path.string(), "height"), "missing: fge gen writes the frames' height");
  return d;
}

DatasetConfig Dataset::config() const {
  if (!fge_) throw Error(directory_, "was not made by fge gen (no manifest.json): no generation configuration");
  const std::string file = directory_ + "/manifest.json";
  return dataset_config_from_json(member(manifest_, "config", file), file, "config");
}

DatasetScene Dataset::load_scene(int scene_index) const {
  if (scene_index < 0 || scene_index >= scene_count_)
    throw Error(directory_, "no scene " + std::to_string(scene_index) + " (the dataset has " +
                                std::to_string(scene_count_) + ")");
  const auto [scene_id, im_id] = image_id(scene_index);
  const fs::path folder = fs::path(directory_) / scene_folder(split_, scene_id);
  const std::string key = std::to_string(im_id), image = six_digits(im_id);
  DatasetScene scene;
  scene.scene_index = scene_index;
  scene.bop_scene_id = scene_id;
  scene.bop_im_id = im_id;
  const std::string camera_file = (folder / "scene_camera.json").string();
  const auto scene_camera = member(read_json(camera_file), key.c_str(), camera_file);
  scene.camera = camera_;
  if (!fge_ || scene_camera.contains("cam_K")) {  // fge's own files carry cam_K too; a foreign one must
    const std::vector<double> K = json::to_numbers(member(scene_camera, "cam_K", camera_file), camera_file, key + ".cam_K", 9);
    scene.camera.fx = K[0], scene.camera.cx = K[2], scene.camera.fy = K[4], scene.camera.cy = K[5];
  }
  scene.camera.depth_scale = scene_camera.contains("depth_scale") || fge_
                                 ? json::to_number(member(scene_camera, "depth_scale", camera_file), camera_file, key + ".depth_scale")
                                 : 1.0;  // BOP's default: depth in mm
  if (!(scene.camera.depth_scale > 0)) throw Error(camera_file, key + ".depth_scale: must be positive");
  if (fge_ || scene_camera.contains("cam_R_w2c")) {
    scene.world_to_camera.linear() = rotation_from_json(member(scene_camera, "cam_R_w2c", camera_file), camera_file, key + ".cam_R_w2c");
    scene.world_to_camera.translation() = vector_from_json(member(scene_camera, "cam_t_w2c", camera_file), camera_file, key + ".cam_t_w2c");
  }

  const fs::path depth_path = folder / "depth" / (image + ".png");
  if (!fge_ && !fs::exists(depth_path) && fs::exists(folder / "depth" / (image + ".tif")))
    throw Error((folder / "depth" / (image + ".tif")).string(), "float TIFF depth of BOP is not read here; convert it to 16-bit PNG");
  const cv::Mat depth = read_png16(depth_path, scene.camera);
  scene.camera.width = depth.cols, scene.camera.height = depth.rows;
  scene.camera.validate(camera_file);
  scene.depth_mm.reset(scene.camera.width, scene.camera.height);
  for (int y = 0; y < scene.camera.height; ++y)
    for (int x = 0; x < scene.camera.width; ++x)
      scene.depth_mm(x, y) = static_cast<float>(decode_depth16(depth.at<std::uint16_t>(y, x), scene.camera.depth_scale));
  const fs::path instance_path = folder / "instance" / (image + ".png");
  if (fge_ || fs::exists(instance_path)) {  // fge's instance map (not part of BOP)
    const cv::Mat ids = read_png16(instance_path, scene.camera);
    scene.instance_id.reset(scene.camera.width, scene.camera.height);
    for (int y = 0; y < scene.camera.height; ++y)
      for (int x = 0; x < scene.camera.width; ++x) scene.instance_id(x, y) = ids.at<std::uint16_t>(y, x);
  }

  const std::string gt_file = (folder / "scene_gt.json").string(), info_file = (folder / "scene_gt_info.json").string();
  if (!fge_ && !fs::exists(gt_file)) return scene;  // a test split without ground truth
  const auto gt = member(read_json(gt_file), key.c_str(), gt_file);
  const bool have_info = fge_ || fs::exists(info_file);
  const nlohmann::json info = have_info ? member(read_json(info_file), key.c_str(), info_file) : nlohmann::json::array();
  if (!gt.is_array() || !info.is_array() || (have_info && gt.size() != info.size()))
    throw Error(gt_file, "scene_gt.json and scene_gt_info.json disagree on the number of parts of image " + key);
  for (std::size_t i = 0; i < gt.size(); ++i) {
    GroundTruthPart part;
    const std::string at = key + "[" + std::to_string(i) + "]";
    part.obj_id = json::to_int(member(gt[i], "obj_id", gt_file), gt_file, at + ".obj_id");
    part.model_to_camera.linear() = rotation_from_json(member(gt[i], "cam_R_m2c", gt_file), gt_file, at + ".cam_R_m2c");
    part.model_to_camera.translation() = vector_from_json(member(gt[i], "cam_t_m2c", gt_file), gt_file, at + ".cam_t_m2c");
    part.instance_id = fge_ ? json::to_int(member(info[i], "instance_id", info_file), info_file, at + ".instance_id")
                            : static_cast<int>(i) + 1;
    if (have_info) part.info = gt_info_from_json(info[i], info_file, at);
    if (part.obj_id < 1) throw Error(json::describe(gt_file, at + ".obj_id"), "must be at least 1");
    if (part.instance_id < 1 || part.instance_id >= kBinInstanceId)
      throw Error(json::describe(info_file, at + ".instance_id"), "must be between 1 and " + std::to_string(kBinInstanceId - 1));
    scene.parts.push_back(part);
  }
  return scene;
}

Dataset Dataset::open_bop(const std::string& directory, const std::string& split) {
  const fs::path root(directory);
  if (!fs::is_directory(root)) throw Error(directory, "not a directory");
  if (fs::exists(root / kProgress) || root.filename().string().ends_with(".partial"))
    throw Error(directory, "is an unfinished fge run, not a dataset (resume it with fge gen --resume)");
  Dataset d;
  d.directory_ = directory;
  d.fge_ = false;
  auto is_scene = [](const fs::directory_entry& e) {
    const std::string name = e.path().filename().string();
    return e.is_directory() && name.size() == 6 && name.find_first_not_of("0123456789") == std::string::npos &&
           fs::exists(e.path() / "scene_camera.json");
  };
  return with_filesystem_errors([&] {
    if (split.empty()) {
      std::vector<std::string> splits;
      for (const auto& e : fs::directory_iterator(root))
        if (e.is_directory())
          for (const auto& s : fs::directory_iterator(e.path()))
            if (is_scene(s)) {
              splits.push_back(e.path().filename().string());
              break;
            }
      std::sort(splits.begin(), splits.end());
      if (splits.empty()) throw Error(directory, "no BOP split folder (SPLIT/NNNNNN/scene_camera.json) in it");
      if (splits.size() > 1) {
        std::string names;
        for (const auto& s : splits) names += (names.empty() ? "" : ", ") + s;
        throw Error(directory, "has several splits (" + names + "): name one");
      }
      d.split_ = splits.front();
    } else {
      d.split_ = split;
      check_split(split, "split");
      if (!fs::is_directory(root / split)) throw Error((root / split).string(), "no such split folder");
    }
    std::vector<int> scene_ids;
    for (const auto& e : fs::directory_iterator(root / d.split_))
      if (is_scene(e)) scene_ids.push_back(std::stoi(e.path().filename().string()));
    std::sort(scene_ids.begin(), scene_ids.end());
    for (const int id : scene_ids) {
      const fs::path file = root / scene_folder(d.split_, id) / "scene_camera.json";
      const nlohmann::json cameras = read_json(file);
      if (!cameras.is_object()) throw Error(file.string(), "must be an object of image id -> camera");
      std::vector<int> ims;
      for (const auto& [key, value] : cameras.items()) {
        int im = -1;
        const auto r = std::from_chars(key.data(), key.data() + key.size(), im);
        if (r.ec != std::errc() || r.ptr != key.data() + key.size() || im < 0)
          throw Error(file.string(), "image id \"" + key + "\" is not a whole number");
        ims.push_back(im);
      }
      std::sort(ims.begin(), ims.end());
      for (const int im : ims) d.images_.emplace_back(id, im);
    }
    if (d.images_.empty()) throw Error((root / d.split_).string(), "holds no images");
    d.scene_count_ = static_cast<int>(d.images_.size());
    const fs::path camera_path = root / "camera.json";
    if (fs::exists(camera_path)) {
      const nlohmann::json j = read_json(camera_path);
      // BOP's camera.json: fx, fy, cx, cy, width, height, depth_scale (the per-image values win).
      d.camera_ = camera_from_json(j, camera_path.string());
    } else {
      d.camera_ = CameraIntrinsics{.fx = 1, .fy = 1, .cx = 0, .cy = 0, .width = 0, .height = 0, .depth_scale = 1};
    }
    return d;
  });
}

int verify_dataset(const std::string& directory) {
  return static_cast<int>(Dataset::open(directory, true).manifest().at("files").size());
}

}  // namespace fge::datasets
