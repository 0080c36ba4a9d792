#include "fge/datasets/dataset.h"

#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/stats.h"
#include "fge/datasets/config.h"
#include "fge/datasets/generate.h"
#include "fge/datasets/sha256.h"
#include "tiny_config.h"
#include "support/error_of.h"

namespace fge::datasets {
namespace {
namespace fs = std::filesystem;

using test_support::tiny_config;

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("fge_dataset_test_" + std::to_string(::getpid()) + "_" +
                                                 ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

using fge::test_support::error_of;

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  Sha256 h;  // the same bytes fed in odd pieces
  const std::string million(1000000, 'a');
  for (std::size_t i = 0; i < million.size(); i += 777) h.update(std::string_view(million).substr(i, 777));
  EXPECT_EQ(h.hex_digest(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(GenerateScene, RendersThePileWithGroundTruth) {
  const DatasetConfig config = tiny_config();
  const GeneratedScene g = generate_scene(config, 0);
  ASSERT_FALSE(g.pile.parts.empty());
  EXPECT_EQ(g.frame.depth_mm.width(), 160);
  EXPECT_EQ(g.model_to_camera.size(), g.pile.parts.size());
  // Parts are seen, and where a part is seen its depth is near its pose's camera depth.
  int part_pixels = 0;
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {
      const int id = g.frame.instance_id(x, y);
      if (id < 1 || id > static_cast<int>(g.pile.parts.size())) continue;
      ++part_pixels;
      if (g.frame.valid(x, y))
        EXPECT_NEAR(g.frame.depth_mm(x, y), g.model_to_camera[id - 1].translation().z(), 20.0);
    }
  EXPECT_GT(part_pixels, 20);
  // Camera 350 mm above the floor looking down: an empty floor pixel reads about 350 mm.
  // (The ideal depth of the floor is exactly 350 mm; the measured one is within the noise.)
  std::vector<double> floor_depths;
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {
      if (g.frame.instance_id(x, y) != kBinInstanceId || std::abs(g.frame.ideal_depth_mm(x, y) - 350.0f) > 0.01f) continue;
      if (!g.frame.valid(x, y)) continue;
      floor_depths.push_back(g.frame.depth_mm(x, y));
      EXPECT_NEAR(g.frame.depth_mm(x, y), 350.0f, 3.0f) << x << "," << y;
    }
  EXPECT_GT(floor_depths.size(), 200u);
  EXPECT_NEAR(median(floor_depths), 350.0, 0.3);
  const GeneratedScene again = generate_scene(config, 0);
  EXPECT_TRUE(again.frame.depth_mm == g.frame.depth_mm);
  EXPECT_TRUE(again.frame.instance_id == g.frame.instance_id);
}

// The default configuration (what `fge gen` and `fge demo` pile) is a real pile, issue 8's goal:
// at least a third of the parts rest on other parts and the median visib_fract (BOP bop19) is at
// most 0.85. One scene here; the medians over more scenes are in datasets/README.md.
TEST(Dataset, DefaultConfigurationIsADeepPile) {
  const fs::path dir = fs::temp_directory_path() / ("fge_default_pile_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  DatasetConfig config;
  config.sensor.threads = 1;
  WriteOptions options;
  options.threads = 1;
  const WriteSummary summary = write_dataset(config, 1, dir.string(), options);
  fs::remove_all(dir);
  EXPECT_EQ(summary.parts, config.pile.count);
  EXPECT_GE(summary.median_resting_on_parts, 1.0 / 3.0);
  EXPECT_LE(summary.median_visib_fract, 0.85);
  EXPECT_GE(summary.median_layers_at_centre, 2.0);
}

TEST(Dataset, WriteThenReadBack) {
  TempDir tmp;
  const DatasetConfig config = tiny_config();
  const auto summary = write_dataset(config, 2, (tmp / "ds").string());
  EXPECT_EQ(summary.scenes, 2);
  EXPECT_FALSE(fs::exists(tmp / "ds.partial"));
  const Dataset ds = Dataset::open((tmp / "ds").string());
  EXPECT_EQ(ds.scene_count(), 2);
  EXPECT_EQ(ds.camera().width, 160);
  EXPECT_EQ(to_json(ds.config()), to_json(config));
  EXPECT_TRUE(fs::exists(tmp / "ds/models/obj_000001.ply"));
  EXPECT_TRUE(fs::exists(tmp / "ds/models/models_info.json"));

  const GeneratedScene g = generate_scene(config, 1);
  const DatasetScene scene = ds.load_scene(1);
  ASSERT_EQ(scene.parts.size(), g.pile.parts.size());
  for (std::size_t i = 0; i < scene.parts.size(); ++i) {
    EXPECT_EQ(scene.parts[i].obj_id, g.pile.parts[i].model + 1);
    EXPECT_EQ(scene.parts[i].instance_id, static_cast<int>(i) + 1);
    EXPECT_TRUE(scene.parts[i].model_to_camera.matrix().isApprox(g.model_to_camera[i].matrix(), 1e-9));
  }
  EXPECT_TRUE(scene.world_to_camera.matrix().isApprox(config.sensor.camera_pose.inverse().matrix(), 1e-12));
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {
      EXPECT_EQ(scene.instance_id(x, y), g.frame.instance_id(x, y));
      const float expected = g.frame.valid(x, y) ? g.frame.depth_mm(x, y) : 0.0f;
      ASSERT_NEAR(scene.depth_mm(x, y), expected, 0.051) << x << "," << y;
    }
  EXPECT_NE(error_of([&] { ds.load_scene(2); }).find("no scene 2"), std::string::npos);
}

TEST(Dataset, ByteIdenticalWhateverThreads) {
  TempDir tmp;
  const DatasetConfig config = tiny_config(5);
  write_dataset(config, 3, (tmp / "one").string(), {.threads = 1});
  write_dataset(config, 3, (tmp / "two").string(), {.threads = 2});
  std::vector<std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(tmp / "one"))
    if (entry.is_regular_file()) files.push_back(fs::relative(entry.path(), tmp / "one").string());
  EXPECT_GT(files.size(), 10u);
  for (const auto& f : files) EXPECT_EQ(file_bytes(tmp / "one" / f), file_bytes(tmp / "two" / f)) << f;
}

TEST(Dataset, TruncatedOrCorruptedFileIsNamed) {
  TempDir tmp;
  const auto dir = tmp / "ds";
  write_dataset(tiny_config(), 1, dir.string());
  const fs::path depth = dir / "test/000000/depth/000000.png";
  const std::string original = file_bytes(depth);
  fs::resize_file(depth, original.size() - 7);
  std::string message = error_of([&] { Dataset::open(dir.string()); });
  EXPECT_NE(message.find("depth/000000.png"), std::string::npos) << message;
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;

  std::string flipped = original;
  flipped[flipped.size() / 2] ^= 0x10;
  std::ofstream(depth, std::ios::binary | std::ios::trunc).write(flipped.data(), flipped.size());
  message = error_of([&] { Dataset::open(dir.string()); });
  EXPECT_NE(message.find("depth/000000.png"), std::string::npos) << message;
  EXPECT_NE(message.find("SHA-256"), std::string::npos) << message;

  std::ofstream(depth, std::ios::binary | std::ios::trunc).write(original.data(), original.size());
  EXPECT_NO_THROW(Dataset::open(dir.string()));
  fs::remove(dir / "test/000000/scene_gt.json");
  message = error_of([&] { Dataset::open(dir.string()); });
  EXPECT_NE(message.find("scene_gt.json"), std::string::npos) << message;
  EXPECT_NE(message.find("missing"), std::string::npos) << message;
}

// Replaces `relative` in the dataset and records its new size and digest in the manifest, as if
// it had been written so: only the reading of its contents can refuse it.
void replace_recorded_file(const fs::path& dir, const std::string& relative, const std::string& bytes) {
  std::ofstream(dir / relative, std::ios::binary | std::ios::trunc) << bytes;
  nlohmann::json manifest = nlohmann::json::parse(file_bytes(dir / "manifest.json"));
  manifest["files"][relative] = {{"bytes", bytes.size()}, {"sha256", sha256_hex(bytes)}};
  std::ofstream(dir / "manifest.json", std::ios::trunc) << manifest.dump(2);
}

// Bad values in each JSON file of a dataset are fge::Errors naming the file and the key: wrong
// types (were nlohmann exceptions: the CLI's "internal error", exit 3), numbers beyond int (were
// undefined casts), a split of "../.." (sent the reader outside the dataset), a matrix that is no
// rotation, a negative depth scale or ids out of range (were read as if fine).
TEST(Dataset, MalformedValuesAreErrorsNamingTheFileAndKey) {
  TempDir tmp;
  const fs::path pristine = tmp / "ds";
  write_dataset(tiny_config(), 1, pristine.string());
  struct Case {
    std::string file, key;
    std::function<void(nlohmann::json&)> edit;
  };
  const std::vector<Case> cases = {
      {"manifest.json", "scenes", [](nlohmann::json& j) { j["scenes"] = 1e20; }},
      {"manifest.json", "scenes", [](nlohmann::json& j) { j["scenes"] = "1"; }},
      {"manifest.json", "split", [](nlohmann::json& j) { j["split"] = "../.."; }},
      {"manifest.json", "split", [](nlohmann::json& j) { j["split"] = 7; }},
      {"manifest.json", "bytes", [](nlohmann::json& j) { j["files"]["camera.json"]["bytes"] = -1; }},
      {"manifest.json", "sha256", [](nlohmann::json& j) { j["files"]["camera.json"]["sha256"] = 5; }},
      {"manifest.json", "format", [](nlohmann::json& j) { j["format"] = nullptr; }},
      {"test/000000/scene_camera.json", "depth_scale", [](nlohmann::json& j) { j["0"]["depth_scale"] = "0.1"; }},
      {"test/000000/scene_camera.json", "depth_scale", [](nlohmann::json& j) { j["0"]["depth_scale"] = -0.1; }},
      {"test/000000/scene_camera.json", "cam_R_w2c", [](nlohmann::json& j) { j["0"]["cam_R_w2c"][4] = nullptr; }},
      {"test/000000/scene_camera.json", "cam_t_w2c", [](nlohmann::json& j) { j["0"]["cam_t_w2c"] = {1, 2}; }},
      {"test/000000/scene_gt.json", "obj_id", [](nlohmann::json& j) { j["0"][0]["obj_id"] = 1.5; }},
      {"test/000000/scene_gt.json", "obj_id", [](nlohmann::json& j) { j["0"][0]["obj_id"] = 3e9; }},
      {"test/000000/scene_gt.json", "obj_id", [](nlohmann::json& j) { j["0"][0]["obj_id"] = 0; }},
      {"test/000000/scene_gt_info.json", "instance_id", [](nlohmann::json& j) { j["0"][0]["instance_id"] = 65535; }},
      {"test/000000/scene_gt.json", "cam_R_m2c", [](nlohmann::json& j) { j["0"][0]["cam_R_m2c"][0] = 2.0; }},
      {"test/000000/scene_gt.json", "parts", [](nlohmann::json& j) { j["0"] = 1; }},
      {"test/000000/scene_gt_info.json", "instance_id", [](nlohmann::json& j) { j["0"][0]["instance_id"] = true; }},
      {"test/000000/scene_gt_info.json", "px_count_visib", [](nlohmann::json& j) { j["0"][0]["px_count_visib"] = -3; }},
      // fuzz_dataset_camera: without a size, Dataset::camera() claimed 0 x 0 for frames of another.
      {"camera.json", "width", [](nlohmann::json& j) { j.erase("width"); j.erase("height"); }},
      {"camera.json", "height", [](nlohmann::json& j) { j.erase("height"); }},
  };
  for (const Case& c : cases) {
    const fs::path dir = tmp / "case";
    fs::remove_all(dir);
    fs::copy(pristine, dir, fs::copy_options::recursive);
    nlohmann::json j = nlohmann::json::parse(file_bytes(dir / c.file));
    c.edit(j);
    if (c.file == "manifest.json")
      std::ofstream(dir / c.file, std::ios::trunc) << j.dump(2);
    else
      replace_recorded_file(dir, c.file, j.dump(2));
    const std::string message = error_of([&] { Dataset::open(dir.string()).load_scene(0); });
    EXPECT_NE(message.find(fs::path(c.file).filename().string()), std::string::npos) << c.file << " " << c.key << ": " << message;
    EXPECT_NE(message.find(c.key), std::string::npos) << c.file << " " << c.key << ": " << message;
  }
  // A folder listed as a file: was a std::filesystem error from file_size, not an fge::Error.
  const fs::path dir = tmp / "case";
  fs::remove_all(dir);
  fs::copy(pristine, dir, fs::copy_options::recursive);
  nlohmann::json manifest = nlohmann::json::parse(file_bytes(dir / "manifest.json"));
  manifest["files"]["test"] = {{"bytes", 1}, {"sha256", "0"}};
  std::ofstream(dir / "manifest.json", std::ios::trunc) << manifest.dump(2);
  EXPECT_NE(error_of([&] { Dataset::open(dir.string()); }).find("listed in manifest.json"), std::string::npos);
}

TEST(Dataset, InterruptedWritingLeavesNoCompleteLookingDataset) {
  TempDir tmp;
  const auto dir = tmp / "ds";
  WriteOptions options;
  options.progress = [](int done, int total) {
    if (done == 1) throw Error("test", "interrupted");
  };
  EXPECT_THROW(write_dataset(tiny_config(), 3, dir.string(), options), Error);
  EXPECT_FALSE(fs::exists(dir));
  // The unfinished run stays for resume_dataset, and never opens as a dataset.
  ASSERT_TRUE(fs::exists(tmp / "ds.partial"));
  EXPECT_NE(error_of([&] { Dataset::open((tmp / "ds.partial").string()); }).find("manifest.json"), std::string::npos);
  // A new run does not silently throw it away; --force starts over.
  EXPECT_NE(error_of([&] { write_dataset(tiny_config(), 1, dir.string()); }).find("--resume"), std::string::npos);
  write_dataset(tiny_config(), 1, dir.string(), {.force = true});
  EXPECT_NO_THROW(Dataset::open(dir.string()));
  EXPECT_FALSE(fs::exists(tmp / "ds.partial"));
}

TEST(Dataset, RefusesToOverwriteUnlessForced) {
  TempDir tmp;
  const auto dir = tmp / "ds";
  write_dataset(tiny_config(1), 1, dir.string());
  const std::string before = file_bytes(dir / "manifest.json");
  EXPECT_NE(error_of([&] { write_dataset(tiny_config(2), 1, dir.string()); }).find("--force"), std::string::npos);
  EXPECT_EQ(file_bytes(dir / "manifest.json"), before);
  write_dataset(tiny_config(2), 1, dir.string(), {.force = true});
  EXPECT_NE(file_bytes(dir / "manifest.json"), before);
  EXPECT_EQ(Dataset::open(dir.string()).config().seed, 2u);
  // Never replaces something that is not a dataset.
  fs::create_directories(tmp / "precious");
  std::ofstream(tmp / "precious/notes.txt") << "keep me";
  EXPECT_THROW(write_dataset(tiny_config(), 1, (tmp / "precious").string(), {.force = true}), Error);
  EXPECT_TRUE(fs::exists(tmp / "precious/notes.txt"));
}

TEST(DatasetConfig, JsonRoundTripAndClearErrors) {
  const DatasetConfig config = tiny_config(77);
  const DatasetConfig back = dataset_config_from_json(to_json(config), "config");
  EXPECT_EQ(to_json(back), to_json(config));
  EXPECT_EQ(back.seed, 77u);
  auto message = [](const char* text) {
    return error_of([&] { dataset_config_from_json(nlohmann::json::parse(text), "gen.json"); });
  };
  EXPECT_NE(message(R"({"seed": -3})").find("gen.json: seed"), std::string::npos);
  EXPECT_NE(message(R"({"sead": 3})").find("gen.json: sead"), std::string::npos);
  EXPECT_NE(message(R"({"split": "a/b"})").find("gen.json: split"), std::string::npos);
  EXPECT_NE(message(R"({"pile": {"count": -1}})").find("gen.json: pile.count"), std::string::npos);
  // Strict types: a fractional count is refused, not truncated; so is a number given as text.
  EXPECT_NE(message(R"({"pile": {"count": 8.5}})").find("gen.json: pile.count: must be a whole number"), std::string::npos);
  EXPECT_NE(message(R"({"pile": {"physics": {"friction": "0.5"}}})").find("pile.physics.friction"), std::string::npos);
  EXPECT_NE(message(R"({"pile": {"parts": [{"kind": "nut", "material": "cheese"}]}})").find("cheese"), std::string::npos);
  EXPECT_NE(message(R"({"pile": {"parts": [{"kind": "nut", "dimensions": {"thickness": 0}}]}})").find("thickness"),
            std::string::npos);
  EXPECT_FALSE(message(R"({"sensor": {"camera": {"fx": -1}}})").empty());
  TempDir tmp;
  std::ofstream(tmp / "bad.json") << "{\"seed\": 1,";
  EXPECT_NE(error_of([&] { load_dataset_config((tmp / "bad.json").string()); }).find("bad.json"), std::string::npos);
  EXPECT_NE(error_of([&] { load_dataset_config((tmp / "none.json").string()); }).find("none.json"), std::string::npos);
  EXPECT_THROW(write_dataset(config, 0, (tmp / "x").string()), Error);
}

TEST(Dataset, PlyOfAPartIsWellFormed) {
  const Part nut = make_part(PartSpec{.kind = "nut"});
  const std::string ply = mesh_to_ply(nut.mesh);
  std::istringstream in(ply);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "ply");
  EXPECT_NE(ply.find("element vertex " + std::to_string(nut.mesh.vertices.size())), std::string::npos);
  EXPECT_NE(ply.find("element face " + std::to_string(nut.mesh.triangles.size())), std::string::npos);
}

}  // namespace
}  // namespace fge::datasets

namespace fge::datasets {
namespace {

TEST(GenerateScene, BinImageRegionHoldsEveryPartPixel) {
  DatasetConfig config;
  config.pile.count = 6;
  config.pile.physics.max_steps = 400;
  config.sensor.camera = {.fx = 145, .fy = 145, .cx = 79.5, .cy = 59.5, .width = 160, .height = 120, .depth_scale = 0.1};
  const GeneratedScene g = generate_scene(config, 2);
  const auto region = bin_image_region(config.pile.bin, config.sensor.camera, config.sensor.camera_pose);
  EXPECT_FALSE(region.inner_at_floor.empty());
  // Seen from above, the rim rectangle encloses the floor rectangle.
  EXPECT_EQ(intersect(region.inner_at_rim, region.inner_at_floor), region.inner_at_floor);
  int part_pixels = 0;
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {
      const int id = g.frame.instance_id(x, y);
      if (id >= 1 && id < kBinInstanceId) {
        ++part_pixels;
        EXPECT_TRUE(region.inner_at_rim.contains(x, y)) << x << "," << y;
      }
    }
  EXPECT_GT(part_pixels, 0);
}

}  // namespace
}  // namespace fge::datasets
