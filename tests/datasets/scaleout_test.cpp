// Scale-out of dataset generation: shards + merge give the unsharded bytes, an interrupted run
// resumes to the same bytes keeping its finished scenes, and bad shard sets are refused by name.
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/datasets/dataset.h"
#include "tiny_config.h"
#include "support/error_of.h"

namespace fge::datasets {
namespace {
namespace fs = std::filesystem;

DatasetConfig tiny_config(std::uint64_t seed = 21) { return test_support::tiny_config(seed); }

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fge_scaleout_test_" + std::to_string(::getpid()) + "_" +
                                                    ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(dir);
  return dir / name;
}

struct Cleanup {
  ~Cleanup() {
    std::error_code ec;
    fs::remove_all(scratch("").parent_path(), ec);
  }
};

std::map<std::string, std::string> all_files(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) {
      std::ifstream in(e.path(), std::ios::binary);
      files[fs::relative(e.path(), root).generic_string()] =
          std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    }
  return files;
}

void expect_same_bytes(const fs::path& a, const fs::path& b) {
  const auto fa = all_files(a), fb = all_files(b);
  ASSERT_EQ(fa.size(), fb.size());
  for (const auto& [path, bytes] : fa) {
    ASSERT_TRUE(fb.count(path)) << path;
    EXPECT_TRUE(fb.at(path) == bytes) << path << " differs";
  }
}

using fge::test_support::error_of;

const DatasetConfig kConfig = tiny_config();
constexpr int kScenes = 5;

// One unsharded reference dataset per test process.
const fs::path& reference() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("fge_scaleout_reference_" + std::to_string(::getpid()));
    fs::remove_all(d);
    write_dataset(kConfig, kScenes, d.string());
    return d;
  }();
  return dir;
}

struct RemoveReference : ::testing::Environment {
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("fge_scaleout_reference_" + std::to_string(::getpid())), ec);
  }
};
const auto* const kRemoveReference = ::testing::AddGlobalTestEnvironment(new RemoveReference);

std::vector<std::string> write_shards(const DatasetConfig& config, int count, const std::string& prefix) {
  std::vector<std::string> dirs;
  for (int i = 0; i < count; ++i) {
    dirs.push_back(scratch(prefix + std::to_string(i)).string());
    fs::remove_all(dirs.back());
    write_dataset(config, kScenes, dirs.back(), {.shard = {i, count}});
  }
  return dirs;
}

TEST(Shards, MergedInAnyOrderGiveTheUnshardedBytes) {
  Cleanup cleanup;
  std::vector<std::string> shards = write_shards(kConfig, 3, "shard");
  // Shard 1 of 3 holds scenes 1..2 of 5, and only those.
  EXPECT_TRUE(fs::exists(fs::path(shards[1]) / "test/000001"));
  EXPECT_TRUE(fs::exists(fs::path(shards[1]) / "test/000002"));
  EXPECT_FALSE(fs::exists(fs::path(shards[1]) / "test/000003"));
  EXPECT_FALSE(fs::exists(fs::path(shards[1]) / "test/000000"));
  // A shard is never passed off as a whole dataset.
  EXPECT_NE(error_of([&] { Dataset::open(shards[1]); }).find("shard 1/3"), std::string::npos);
  std::swap(shards[0], shards[2]);
  const WriteSummary summary = merge_datasets(scratch("merged").string(), shards);
  EXPECT_EQ(summary.scenes, kScenes);
  expect_same_bytes(reference(), scratch("merged"));
  EXPECT_NO_THROW(Dataset::open(scratch("merged").string()));
}

TEST(Shards, BadShardSetsAreRefusedByName) {
  Cleanup cleanup;
  const std::vector<std::string> shards = write_shards(kConfig, 2, "shard");
  const std::string out = scratch("merged").string();
  auto merge_error = [&](const std::vector<std::string>& in) {
    const std::string e = error_of([&] { merge_datasets(out, in); });
    EXPECT_FALSE(fs::exists(out)) << e;
    EXPECT_FALSE(fs::exists(out + ".partial")) << e;
    return e;
  };
  // Overlapping: the same shard twice (and so shard 1 missing).
  const fs::path copy = scratch("copy_of_0");
  fs::copy(shards[0], copy, fs::copy_options::recursive);
  std::string e = merge_error({shards[0], copy.string()});
  EXPECT_NE(e.find("overlaps"), std::string::npos) << e;
  EXPECT_NE(e.find("shard 0/2"), std::string::npos) << e;
  e = merge_error({shards[0]});
  EXPECT_NE(e.find("shard 1/2"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;

  // Shards of another seed, and of another configuration.
  const std::vector<std::string> other_seed = write_shards(tiny_config(99), 2, "seed99_");
  e = merge_error({shards[0], other_seed[1]});
  EXPECT_NE(e.find(other_seed[1]), std::string::npos) << e;
  EXPECT_NE(e.find("seed 99"), std::string::npos) << e;
  DatasetConfig more_parts = kConfig;
  more_parts.pile.count = kConfig.pile.count + 1;
  const std::vector<std::string> other_config = write_shards(more_parts, 2, "more_parts_");
  e = merge_error({other_config[0], shards[1]});
  EXPECT_NE(e.find("config.pile.count"), std::string::npos) << e;
  // Another shard count: 3 shards' shard 2 does not complete 2 shards' shard 0.
  const std::vector<std::string> thirds = write_shards(kConfig, 3, "third");
  e = merge_error({shards[0], thirds[2]});
  EXPECT_NE(e.find("shard 2/3"), std::string::npos) << e;

  // An altered file in a shard, and a whole dataset given as a shard.
  const fs::path altered = scratch("altered");
  fs::copy(shards[1], altered, fs::copy_options::recursive);
  std::ofstream(altered / "test/000003/scene_gt.json", std::ios::app) << " ";
  e = merge_error({shards[0], altered.string()});
  EXPECT_NE(e.find("test/000003/scene_gt.json"), std::string::npos) << e;
  e = merge_error({shards[0], reference().string()});
  EXPECT_NE(e.find("not a shard"), std::string::npos) << e;
  // An unfinished shard (no manifest yet).
  fs::remove(altered / "manifest.json");
  e = merge_error({shards[0], altered.string()});
  EXPECT_NE(e.find("manifest.json"), std::string::npos) << e;

  EXPECT_NE(error_of([&] { write_dataset(kConfig, 3, scratch("x").string(), {.shard = {4, 4}}); }).find("shard 4/4"),
            std::string::npos);
  EXPECT_NE(error_of([&] { write_dataset(kConfig, 3, scratch("x").string(), {.shard = {0, 4}}); }).find("more shards"),
            std::string::npos);
}

ino_t inode(const fs::path& p) {
  struct stat st {};
  EXPECT_EQ(::stat(p.c_str(), &st), 0) << p;
  return st.st_ino;
}

TEST(Resume, KeepsFinishedScenesAndEndsWithTheSameBytes) {
  Cleanup cleanup;
  const fs::path dir = scratch("ds"), partial = scratch("ds.partial");
  WriteOptions stop_after_two;
  stop_after_two.progress = [](int done, int) {
    if (done == 2) throw Error("test", "interrupted");
  };
  EXPECT_THROW(write_dataset(kConfig, kScenes, dir.string(), stop_after_two), Error);
  EXPECT_FALSE(fs::exists(dir));
  // Not a dataset yet, and it says how to go on.
  EXPECT_NE(error_of([&] { Dataset::open(partial.string()); }).find("--resume"), std::string::npos);
  EXPECT_NE(error_of([&] { write_dataset(kConfig, kScenes, dir.string()); }).find("--resume"), std::string::npos);
  ASSERT_TRUE(fs::exists(partial / "test/000000"));
  ASSERT_TRUE(fs::exists(partial / "test/000001"));
  EXPECT_FALSE(fs::exists(partial / "test/000002"));
  // A scene that was being written when the process died.
  fs::create_directories(partial / "test/000002.inflight/depth");
  std::ofstream(partial / "test/000002.inflight/depth/000000.png") << "half a PNG";
  const ino_t kept = inode(partial / "test/000001/depth/000000.png");

  int calls = 0;
  const WriteSummary summary = resume_dataset(dir.string(), {.threads = 2, .progress = [&](int, int) { ++calls; }});
  EXPECT_EQ(calls, kScenes - 2);  // only the unfinished scenes were generated
  EXPECT_EQ(summary.scenes, kScenes);
  EXPECT_EQ(inode(dir / "test/000001/depth/000000.png"), kept);  // the finished scene was kept, not redone
  EXPECT_FALSE(fs::exists(partial));
  expect_same_bytes(reference(), dir);

  EXPECT_NE(error_of([&] { resume_dataset(dir.string()); }).find("nothing to resume"), std::string::npos);
  EXPECT_NE(error_of([&] { resume_dataset(scratch("never").string()); }).find("nothing to resume"), std::string::npos);
}

TEST(Resume, ShardResumesAsAShardAndForceStartsOver) {
  Cleanup cleanup;
  const fs::path dir = scratch("s1"), partial = scratch("s1.partial");
  WriteOptions stop;
  stop.shard = {1, 2};
  stop.progress = [](int done, int) {
    if (done == 1) throw Error("test", "interrupted");
  };
  EXPECT_THROW(write_dataset(kConfig, kScenes, dir.string(), stop), Error);
  resume_dataset(dir.string());
  const nlohmann::json manifest = json::read_file((dir / "manifest.json").string());
  EXPECT_EQ(manifest.at("shard").at("index"), 1);
  EXPECT_EQ(manifest.at("shard").at("first_scene"), 2);
  EXPECT_EQ(manifest.at("shard").at("end_scene"), 5);
  const fs::path s0 = scratch("s0");
  write_dataset(kConfig, kScenes, s0.string(), {.shard = {0, 2}});
  merge_datasets(scratch("merged").string(), {dir.string(), s0.string()});
  expect_same_bytes(reference(), scratch("merged"));

  // A stray folder in an unfinished run is not silently taken in.
  EXPECT_THROW(write_dataset(kConfig, kScenes, scratch("t").string(), stop), Error);
  fs::create_directories(scratch("t.partial") / "test/000000");  // scene 0 is not shard 1's
  EXPECT_NE(error_of([&] { resume_dataset(scratch("t").string()); }).find("does not belong"), std::string::npos);
  write_dataset(kConfig, kScenes, scratch("t").string(), {.force = true, .shard = {1, 2}});
  expect_same_bytes(dir, scratch("t"));
}

}  // namespace
}  // namespace fge::datasets
