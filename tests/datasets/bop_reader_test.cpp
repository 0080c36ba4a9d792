// Dataset::open_bop, the reader for BOP datasets made elsewhere: our own output read back as a
// foreign BOP dataset agrees with Dataset::open; a dataset built by hand in the bop_toolkit layout
// (several images per scene, cam_K per image, no depth_scale, no scene_gt_info, no camera.json,
// scene ids with gaps) is read in scene then image order; malformed ones are errors naming the file.

#include <filesystem>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fge/core/error.h"
#include "fge/datasets/dataset.h"
#include "tiny_config.h"
#include "support/error_of.h"

namespace fge::datasets {
namespace {
namespace fs = std::filesystem;

fs::path scratch() {
  const fs::path dir = fs::temp_directory_path() / ("fge_bop_reader_test_" + std::to_string(::getpid()) + "_" +
                                                    ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

using fge::test_support::error_of;

void write_json(const fs::path& path, const nlohmann::json& j) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << j.dump(1);
}

// A w x h 16-bit depth PNG, every pixel `value` but (0, 0), which is 0 (no depth).
void write_depth(const fs::path& path, int w, int h, std::uint16_t value) {
  fs::create_directories(path.parent_path());
  cv::Mat depth(h, w, CV_16UC1, cv::Scalar(value));
  depth.at<std::uint16_t>(0, 0) = 0;
  ASSERT_TRUE(cv::imwrite(path.string(), depth));
}

nlohmann::json gt_entry(int obj_id, double tz) {
  return {{"obj_id", obj_id}, {"cam_R_m2c", {1, 0, 0, 0, 1, 0, 0, 0, 1}}, {"cam_t_m2c", {1.0, 2.0, tz}}};
}

// Two scenes, 000001 (images 0 and 3) and 000004 (image 7), in split "test_primesense".
fs::path hand_built(const fs::path& root) {
  const fs::path split = root / "test_primesense";
  write_json(split / "000001/scene_camera.json",
             {{"0", {{"cam_K", {500, 0, 20, 0, 510, 15, 0, 0, 1}}}},  // no depth_scale: 1 (mm)
              {"3", {{"cam_K", {400, 0, 19.5, 0, 400, 14.5, 0, 0, 1}}, {"depth_scale", 0.1}}}});
  write_depth(split / "000001/depth/000000.png", 40, 30, 700);
  write_depth(split / "000001/depth/000003.png", 40, 30, 7000);
  write_json(split / "000001/scene_gt.json", {{"0", {gt_entry(2, 650), gt_entry(1, 640)}}, {"3", {gt_entry(1, 600)}}});
  write_json(split / "000004/scene_camera.json", {{"7", {{"cam_K", {300, 0, 10, 0, 300, 8, 0, 0, 1}}, {"depth_scale", 1}}}});
  write_depth(split / "000004/depth/000007.png", 20, 16, 512);  // no scene_gt.json: a test split
  return root;
}

TEST(BopReader, OwnOutputReadsBackAsForeignBop) {
  const fs::path dir = scratch() / "ds";
  const DatasetConfig config = test_support::tiny_config(31);
  write_dataset(config, 2, dir.string());
  const Dataset own = Dataset::open(dir.string());
  // Without its manifest, the same folder is a BOP dataset made elsewhere.
  fs::remove(dir / "manifest.json");
  const Dataset bop = Dataset::open_bop(dir.string());
  EXPECT_FALSE(bop.made_by_fge());
  EXPECT_TRUE(own.made_by_fge());
  EXPECT_EQ(bop.split(), config.split);
  ASSERT_EQ(bop.scene_count(), own.scene_count());
  EXPECT_NE(error_of([&] { bop.config(); }).find("not made by fge gen"), std::string::npos);
  for (int k = 0; k < own.scene_count(); ++k) {
    const DatasetScene a = own.load_scene(k), b = bop.load_scene(k);
    EXPECT_EQ(bop.image_id(k), std::make_pair(k, 0));
    EXPECT_EQ(b.bop_scene_id, k);
    EXPECT_EQ(b.bop_im_id, 0);
    EXPECT_EQ(b.camera.fx, a.camera.fx);
    EXPECT_EQ(b.camera.cy, a.camera.cy);
    EXPECT_EQ(b.camera.width, a.camera.width);
    EXPECT_EQ(b.camera.depth_scale, a.camera.depth_scale);
    EXPECT_TRUE(b.world_to_camera.isApprox(a.world_to_camera));
    ASSERT_EQ(b.depth_mm.width(), a.depth_mm.width());
    ASSERT_EQ(b.depth_mm.height(), a.depth_mm.height());
    for (int y = 0; y < a.depth_mm.height(); ++y)
      for (int x = 0; x < a.depth_mm.width(); ++x) {
        ASSERT_EQ(b.depth_mm(x, y), a.depth_mm(x, y)) << "scene " << k << " pixel " << x << "," << y;
        ASSERT_EQ(b.instance_id(x, y), a.instance_id(x, y)) << "scene " << k << " pixel " << x << "," << y;
      }
    ASSERT_EQ(b.parts.size(), a.parts.size());
    ASSERT_FALSE(a.parts.empty());
    for (std::size_t i = 0; i < a.parts.size(); ++i) {
      EXPECT_EQ(b.parts[i].obj_id, a.parts[i].obj_id);
      EXPECT_EQ(b.parts[i].instance_id, a.parts[i].instance_id);  // fge writes gt index + 1 too
      EXPECT_TRUE(b.parts[i].model_to_camera.isApprox(a.parts[i].model_to_camera));
      EXPECT_EQ(b.parts[i].info.px_count_visib, a.parts[i].info.px_count_visib);
      EXPECT_EQ(b.parts[i].info.bbox_obj, a.parts[i].info.bbox_obj);
      EXPECT_EQ(b.parts[i].info.visib_fract, a.parts[i].info.visib_fract);
    }
  }
}

TEST(BopReader, HandBuiltDatasetInSceneThenImageOrder) {
  const fs::path root = hand_built(scratch() / "bop");
  const Dataset d = Dataset::open_bop(root.string());
  EXPECT_EQ(d.split(), "test_primesense");
  ASSERT_EQ(d.scene_count(), 3);
  EXPECT_EQ(d.image_id(0), std::make_pair(1, 0));
  EXPECT_EQ(d.image_id(1), std::make_pair(1, 3));
  EXPECT_EQ(d.image_id(2), std::make_pair(4, 7));

  const DatasetScene s0 = d.load_scene(0);
  EXPECT_EQ(s0.camera.fx, 500);
  EXPECT_EQ(s0.camera.fy, 510);
  EXPECT_EQ(s0.camera.cx, 20);
  EXPECT_EQ(s0.camera.width, 40);
  EXPECT_EQ(s0.camera.height, 30);
  EXPECT_EQ(s0.camera.depth_scale, 1.0);
  EXPECT_FLOAT_EQ(s0.depth_mm(5, 5), 700.0f);
  EXPECT_EQ(s0.depth_mm(0, 0), 0.0f);  // no depth
  EXPECT_EQ(s0.instance_id.width(), 0);  // BOP has no instance map
  ASSERT_EQ(s0.parts.size(), 2u);
  EXPECT_EQ(s0.parts[0].obj_id, 2);
  EXPECT_EQ(s0.parts[0].instance_id, 1);
  EXPECT_EQ(s0.parts[1].instance_id, 2);
  EXPECT_DOUBLE_EQ(s0.parts[1].model_to_camera.translation().z(), 640.0);

  const DatasetScene s1 = d.load_scene(1);
  EXPECT_EQ(s1.bop_scene_id, 1);
  EXPECT_EQ(s1.bop_im_id, 3);
  EXPECT_EQ(s1.camera.fx, 400);
  EXPECT_EQ(s1.camera.depth_scale, 0.1);
  EXPECT_FLOAT_EQ(s1.depth_mm(5, 5), 700.0f);  // 7000 x 0.1 mm
  ASSERT_EQ(s1.parts.size(), 1u);

  const DatasetScene s2 = d.load_scene(2);
  EXPECT_EQ(s2.camera.width, 20);
  EXPECT_EQ(s2.camera.height, 16);
  EXPECT_TRUE(s2.parts.empty());  // no ground truth
  EXPECT_NE(error_of([&] { d.load_scene(3); }).find("no scene 3"), std::string::npos);
  // Naming the split gives the same; a split that is not there is named.
  EXPECT_EQ(Dataset::open_bop(root.string(), "test_primesense").scene_count(), 3);
  const std::string e = error_of([&] { Dataset::open_bop(root.string(), "train"); });
  EXPECT_NE(e.find((root / "train").string()), std::string::npos) << e;
}

TEST(BopReader, MalformedDatasetIsAnErrorNamingTheFile) {
  const fs::path base = scratch();
  int n = 0;
  // Each case: a fresh hand-built dataset, one file spoiled, the error must name that file.
  auto expect_named = [&](const std::function<fs::path(const fs::path&)>& spoil, const std::string& also) {
    const fs::path root = hand_built(base / ("case" + std::to_string(n++)));
    const fs::path bad = spoil(root);
    const std::string e = error_of([&] {
      const Dataset d = Dataset::open_bop(root.string());
      for (int k = 0; k < d.scene_count(); ++k) d.load_scene(k);
    });
    EXPECT_NE(e.find(bad.string()), std::string::npos) << "case " << n - 1 << ": " << e;
    EXPECT_NE(e.find(also), std::string::npos) << "case " << n - 1 << ": " << e;
  };
  const std::string scene1 = "test_primesense/000001/";
  expect_named([&](const fs::path& r) {
    write_json(r / scene1 / "scene_camera.json", {{"0", {{"cam_K", {500, 0, 20, 0, 510, 15, 0, 0}}}}});  // 8 numbers
    return r / scene1 / "scene_camera.json";
  }, "cam_K");
  expect_named([&](const fs::path& r) {
    std::ofstream(r / scene1 / "scene_camera.json") << "{\"0\": {\"cam_K\": [1, 2";  // truncated
    return r / scene1 / "scene_camera.json";
  }, "");
  expect_named([&](const fs::path& r) {
    write_json(r / scene1 / "scene_camera.json", {{"zero", {{"cam_K", {500, 0, 20, 0, 510, 15, 0, 0, 1}}}}});
    return r / scene1 / "scene_camera.json";
  }, "zero");
  expect_named([&](const fs::path& r) {
    fs::remove(r / scene1 / "depth/000003.png");
    return r / scene1 / "depth/000003.png";
  }, "");
  expect_named([&](const fs::path& r) {
    std::ofstream(r / scene1 / "depth/000000.png") << "not a PNG";
    return r / scene1 / "depth/000000.png";
  }, "PNG");
  expect_named([&](const fs::path& r) {
    write_json(r / scene1 / "scene_gt.json", {{"0", {gt_entry(2, 650), {{"obj_id", 1}}}}, {"3", {gt_entry(1, 600)}}});
    return r / scene1 / "scene_gt.json";
  }, "cam_R_m2c");
  expect_named([&](const fs::path& r) {
    write_json(r / scene1 / "scene_gt.json", {{"0", {gt_entry(0, 650)}}, {"3", {gt_entry(1, 600)}}});
    return r / scene1 / "scene_gt.json";
  }, "obj_id");
  expect_named([&](const fs::path& r) {
    write_json(r / scene1 / "scene_gt_info.json", {{"0", {{{"visib_fract", 0.5}}}}, {"3", nlohmann::json::array()}});
    return r / scene1 / "scene_gt.json";  // two parts in scene_gt.json, one in scene_gt_info.json
  }, "disagree");
  expect_named([&](const fs::path& r) {
    write_json(r / "camera.json", {{"fx", 500}, {"fy", 500}, {"cx", 20}, {"cy", 15}, {"lens", 3}});
    return r / "camera.json";
  }, "lens");
  // Found by fuzz_dataset_camera: a camera.json giving a height but no width was not checked
  // against the frames, so Dataset::camera() claimed a size no frame had.
  expect_named([&](const fs::path& r) {
    write_json(r / "camera.json", {{"fx", 500}, {"fy", 500}, {"cx", 20}, {"cy", 15}, {"height", 116}});
    return r / scene1 / "depth/000000.png";
  }, "differs from the camera's 0x116");
  // Not a dataset at all, or several splits without one named.
  const fs::path empty = base / "empty";
  fs::create_directories(empty);
  EXPECT_NE(error_of([&] { Dataset::open_bop(empty.string()); }).find(empty.string()), std::string::npos);
  const fs::path two = hand_built(base / "two");
  fs::copy(two / "test_primesense", two / "val", fs::copy_options::recursive);
  const std::string e = error_of([&] { Dataset::open_bop(two.string()); });
  EXPECT_NE(e.find("several splits"), std::string::npos) << e;
  fs::remove_all(base);
}

}  // namespace
}  // namespace fge::datasets
