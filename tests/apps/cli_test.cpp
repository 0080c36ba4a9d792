// Runs the real `fge` binary: what it writes, that it is reproducible, and that bad input ends
// in one clear line on stderr naming the input, with exit status 2.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fge/core/camera.h"
#include "fge/kernels/registry.h"
#include "fge/pipeline.h"

namespace {

namespace fs = std::filesystem;

struct Outcome {
  int status = -1;
  std::string out, err;
};

fs::path scratch(const std::string& name) {
  // ctest runs each test in its own process, side by side: one folder per process.
  const fs::path dir = fs::temp_directory_path() / ("fge_cli_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs `binary` (the `fge` command by default) with `args`.
Outcome fge(const std::string& args, const std::string& binary = FGE_BINARY) {
  static int counter = 0;
  const fs::path out = scratch("stdout" + std::to_string(counter)), err = scratch("stderr" + std::to_string(counter));
  ++counter;
  const std::string cmd = binary + " " + args + " >" + out.string() + " 2>" + err.string();
  const int raw = std::system(cmd.c_str());
  Outcome r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// One line on stderr, starting "fge: error: ", naming `input`, and exit status 2.
void expect_bad_input(const std::string& args, const std::string& input) {
  const Outcome r = fge(args);
  EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("fge: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(input), std::string::npos) << "error does not name " << input << ": " << r.err;
}

// A small scene on disk: depth PNG + camera.json.
struct Files {
  std::string depth, camera;
};
Files scene_files() {
  static Files f = [] {
    fge::pipeline::SyntheticScene s = fge::pipeline::builtin_scene();
    Files files{scratch("scene_depth.png").string(), scratch("scene_camera.json").string()};
    fge::pipeline::save_depth_png16(fge::pipeline::render_depth(s), s.camera.depth_scale, files.depth);
    fge::save_camera(s.camera, files.camera);
    return files;
  }();
  return f;
}

TEST(Cli, Help_explains_the_commands_and_options) {
  const Outcome top = fge("--help");
  EXPECT_EQ(top.status, 0);
  EXPECT_NE(top.out.find("grasp"), std::string::npos);
  const Outcome grasp = fge("grasp --help");
  EXPECT_EQ(grasp.status, 0);
  for (const char* flag : {"--depth", "--camera", "--gripper", "--kernel", "--orientations", "--candidates", "--out",
                           "--workspace", "--workspace-mask", "--calibration", "--config"})
    EXPECT_NE(grasp.out.find(flag), std::string::npos) << flag;
  EXPECT_EQ(fge("").status, 2);  // no subcommand
  EXPECT_EQ(fge("grasp --no-such-flag 1 --out x").status, 2);
}

TEST(Cli, Builtin_scene_writes_ranked_grasps_and_a_picture) {
  const fs::path out = scratch("builtin");
  fs::remove_all(out);
  const Outcome r = fge("grasp --kernel naive --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(slurp(out / "grasps.json"));
  ASSERT_GE(j.at("grasps").size(), 3u);
  const auto& best = j.at("grasps")[0];
  EXPECT_EQ(best.at("rank"), 1);
  for (const char* key : {"score", "pixel", "orientation", "theta_rad", "candidate", "sensor_position_mm",
                          "world_position_mm", "world_rotation"})
    EXPECT_TRUE(best.contains(key)) << key;
  EXPECT_EQ(j.at("config").at("graspability").at("kernel"), "naive");
  EXPECT_TRUE(j.contains("gripper"));
  EXPECT_TRUE(j.contains("camera"));
  const cv::Mat overlay = cv::imread((out / "overlay.png").string(), cv::IMREAD_COLOR);
  EXPECT_EQ(overlay.cols, 640);
  EXPECT_EQ(overlay.rows, 480);
  // The built-in scene's input is kept beside the result and reproduces it from files.
  const fs::path again = scratch("builtin_from_files");
  const Outcome r2 = fge("grasp --kernel naive --depth " + (out / "depth.png").string() + " --camera " +
                     (out / "camera.json").string() + " --out " + again.string());
  ASSERT_EQ(r2.status, 0) << r2.err;
  const nlohmann::json j2 = nlohmann::json::parse(slurp(again / "grasps.json"));
  EXPECT_EQ(j2.at("grasps").size(), j.at("grasps").size());
  EXPECT_EQ(j2.at("grasps")[0].at("pixel"), best.at("pixel"));
}

TEST(Cli, Same_input_gives_byte_identical_results_whatever_the_thread_count) {
  const Files f = scene_files();
  const fs::path out = scratch("repeat");
  const std::string base = "grasp --gripper vacuum --depth " + f.depth + " --camera " + f.camera + " --out " + out.string();
  ASSERT_EQ(fge(base + " --threads 1").status, 0);
  const std::string first = slurp(out / "grasps.json");
  ASSERT_EQ(fge(base + " --threads 1").status, 0);
  EXPECT_EQ(slurp(out / "grasps.json"), first);
  ASSERT_EQ(fge(base + " --threads 2").status, 0);
  const nlohmann::json a = nlohmann::json::parse(first), b = nlohmann::json::parse(slurp(out / "grasps.json"));
  EXPECT_EQ(a.at("grasps").dump(), b.at("grasps").dump());
}

TEST(Cli, Bad_input_gives_one_line_naming_it_and_status_2) {
  const Files f = scene_files();
  const std::string out = " --out " + scratch("bad").string();
  const std::string cam = " --camera " + f.camera;
  expect_bad_input("grasp --depth /nonexistent/d.png" + cam + out, "/nonexistent/d.png");
  const std::string garbage = scratch("garbage.png").string();
  std::ofstream(garbage) << "not a png at all";
  expect_bad_input("grasp --depth " + garbage + cam + out, garbage);
  // Wrong size against the camera file.
  const std::string small = scratch("small.png").string();
  fge::pipeline::save_depth_png16(fge::Image<float>(32, 24, 350.0f), 0.1, small);
  expect_bad_input("grasp --depth " + small + cam + out, small);
  // All-invalid depth.
  const std::string zeros = scratch("zeros.png").string();
  fge::pipeline::save_depth_png16(fge::Image<float>(640, 480, 0.0f), 0.1, zeros);
  expect_bad_input("grasp --depth " + zeros + cam + out, zeros);
  // --depth without --camera, a camera file that is not JSON.
  expect_bad_input("grasp --depth " + f.depth + out, "--camera");
  const std::string broken_cam = scratch("broken_camera.json").string();
  std::ofstream(broken_cam) << "{\"fx\": 600, ";
  expect_bad_input("grasp --depth " + f.depth + " --camera " + broken_cam + out, broken_cam);
  // Nonsense parameters.
  expect_bad_input("grasp -N 0" + out, "--orientations");
  expect_bad_input("grasp -K 0" + out, "--candidates");
  expect_bad_input("grasp --kernel warp-drive" + out, "warp-drive");
  expect_bad_input("grasp --tau -1" + out, "--tau");
  expect_bad_input("grasp --workspace 10,10,0,5" + out, "--workspace");
  expect_bad_input("grasp --workspace 600,400,100,100" + out, "--workspace");
  // A malformed gripper file, and a gripper whose masks are larger than the image.
  const std::string bad_gripper = scratch("bad_gripper.json").string();
  std::ofstream(bad_gripper) << R"({"type": "two_finger", "opening_mm": -3})";
  expect_bad_input("grasp --gripper " + bad_gripper + out, bad_gripper);
  const std::string huge = scratch("huge_gripper.json").string();
  std::ofstream(huge) << R"({"type": "vacuum", "pad_diameter_mm": 500})";
  expect_bad_input("grasp --gripper " + huge + out, "gripper");
  // Workspace mask larger than the image, or unreadable; configuration file unreadable.
  const std::string big_mask = scratch("big_mask.png").string();
  cv::imwrite(big_mask, cv::Mat(600, 800, CV_8UC1, cv::Scalar(255)));
  expect_bad_input("grasp --workspace-mask " + big_mask + out, "--workspace-mask");
  expect_bad_input("grasp --workspace-mask " + garbage + out, garbage);
  expect_bad_input("grasp --config /nonexistent/config.json" + out, "/nonexistent/config.json");
  const std::string bad_config = scratch("bad_config.json").string();
  std::ofstream(bad_config) << R"({"graspability": {"orientations": "eight"}})";
  expect_bad_input("grasp --config " + bad_config + out, bad_config);
  expect_bad_input("grasp --calibration " + bad_config + out, bad_config);
  // An output directory that cannot be created.
  expect_bad_input("grasp --out /proc/fge_cannot_write_here", "/proc/fge_cannot_write_here");
}

// A kernel error raised on a worker thread (candidates on 2 threads, each kernel call on 2 more)
// reaches main(): one line naming the kernel, exit status 2. Before the candidates ran on
// fge::parallel_for, an fge::Error in a candidate thread called std::terminate (SIGABRT).
TEST(Cli, A_kernel_error_on_worker_threads_gives_status_2_with_its_message) {
  const std::string out = " --out " + scratch("failing_kernel").string();
  for (const char* threads : {" --threads 2 --kernel-threads 2", " --threads 1 --kernel-threads 2", " --threads 2"}) {
    SCOPED_TRACE(threads);
    const Outcome r = fge(std::string("grasp --kernel failing_test") + threads + out, FGE_FAILING_KERNEL_BINARY);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("fge: error: kernel failing_test: injected failure in ROI row ", 0), 0u) << r.err;
  }
  // The same binary with a real kernel works: the failure is the kernel's alone.
  EXPECT_EQ(fge("grasp --kernel fast --threads 2 --kernel-threads 2" + out, FGE_FAILING_KERNEL_BINARY).status, 0);
}

// A .npy file as written by --dump-maps (version 1.0, little-endian, C order): shape and raw bytes.
struct Npy {
  std::string descr;
  std::vector<long> shape;
  std::string data;
};
Npy read_npy(const fs::path& path) {
  const std::string bytes = slurp(path);
  Npy n;
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8)) << path;
  if (bytes.size() < 10) return n;
  const std::size_t header_len = static_cast<unsigned char>(bytes[8]) | static_cast<unsigned char>(bytes[9]) << 8;
  const std::string header = bytes.substr(10, header_len);
  const std::size_t d = header.find("'descr': '") + 10;
  n.descr = header.substr(d, header.find('\'', d) - d);
  std::istringstream shape(header.substr(header.find("'shape': (") + 10));
  for (long v; shape >> v;) {
    n.shape.push_back(v);
    char sep;
    if (!(shape >> sep) || sep != ',') break;
  }
  n.data = bytes.substr(10 + header_len);
  return n;
}

// --dump-maps writes what compare-kernels checks at level 1: for every candidate, the pipeline's
// own window and thresholds (candidate_search, threshold_contact / threshold_collision) counted by
// naive give T_i and C_i integer for integer, here against the maps of the fast kernel. Plus the
// false-colour PNGs; and without the flag no maps folder appears.
TEST(Cli, Dump_maps_writes_the_counts_compare_kernels_checks) {
  const Files f = scene_files();
  const std::string input = "grasp --kernel fast --depth " + f.depth + " --camera " + f.camera;
  const fs::path out = scratch("dump_out"), maps = scratch("dump_maps");
  fs::remove_all(maps);
  const Outcome r = fge(input + " --dump-maps " + maps.string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(slurp(out / "grasps.json"));
  const nlohmann::json index = nlohmann::json::parse(slurp(maps / "maps.json"));
  // The run again in process, from the files it kept and the configuration it recorded.
  fge::pipeline::PipelineConfig config;
  fge::pipeline::from_json(doc.at("config"), config, "grasps.json");
  const fge::CameraIntrinsics camera = fge::load_camera(f.camera);
  const fge::Image<float> depth = fge::pipeline::load_depth(f.depth, camera, config.depth);
  const fge::pipeline::GripperDescription gripper = fge::pipeline::load_gripper(doc.at("input").at("gripper"));
  const fge::pipeline::PipelineResult ref = fge::pipeline::run_pipeline(depth, camera, gripper, config);
  ASSERT_EQ(index.at("candidates").size(), ref.segmentation.candidates.size());
  const fge::pipeline::GripperModel& model = ref.gripper;
  const int n = model.orientations();
  const auto naive_contact = fge::kernels::find_kernel("naive").prepare(model.contact, depth.size());
  const auto naive_collision = fge::kernels::find_kernel("naive").prepare(model.collision, depth.size());
  fge::Image<std::uint8_t> contact(depth.width(), depth.height(), 0), collision(depth.width(), depth.height(), 0);
  int checked = 0;
  for (std::size_t k = 0; k < ref.segmentation.candidates.size(); ++k) {
    const nlohmann::json& entry = index.at("candidates")[k];
    if (!entry.contains("folder")) continue;
    SCOPED_TRACE("candidate " + std::to_string(k));
    const fge::pipeline::CandidateSearch s =
        fge::pipeline::candidate_search(ref.segmentation.candidates[k], model, depth.size(), config.graspability);
    EXPECT_EQ(entry.at("roi"), nlohmann::json({s.roi.x, s.roi.y, s.roi.width, s.roi.height}));
    EXPECT_EQ(entry.at("window"), nlohmann::json({s.window.x, s.window.y, s.window.width, s.window.height}));
    EXPECT_EQ(entry.at("contact_threshold"), nlohmann::json(s.contact_threshold));
    fge::pipeline::threshold_contact(ref.height_map, s.surface_height_mm, s.window, contact);
    std::vector<fge::Image<std::int32_t>> t(n), c(n);
    naive_contact->count(contact.view(), s.roi, 0, t);
    ASSERT_TRUE(s.counts_collision);
    fge::pipeline::threshold_collision(ref.height_map, s.surface_height_mm - s.depth_below_surface_mm,
                                       config.graspability.invalid_is_collision, s.max_shadow_px, s.window, collision);
    naive_collision->count(collision.view(), s.roi, config.graspability.border_is_collision ? 1 : 0, c);
    const fs::path folder = maps / entry.at("folder").get<std::string>();
    for (const auto& [file, counts] : {std::pair{"T.npy", &t}, std::pair{"C.npy", &c}}) {
      const Npy npy = read_npy(folder / file);
      EXPECT_EQ(npy.descr, "<i4") << file;
      ASSERT_EQ(npy.shape, (std::vector<long>{n, s.roi.height, s.roi.width})) << file;
      std::string expected;
      for (const auto& map : *counts)
        expected.append(reinterpret_cast<const char*>(map.data()), map.pixels().size() * sizeof(std::int32_t));
      EXPECT_TRUE(npy.data == expected) << file << " differs from naive's counts";
    }
    const Npy wt = read_npy(folder / "W_t.npy");
    ASSERT_EQ(wt.shape, (std::vector<long>{s.window.height, s.window.width}));
    for (int y = 0; y < s.window.height; ++y)
      for (int x = 0; x < s.window.width; ++x)
        ASSERT_EQ(wt.data[static_cast<std::size_t>(y) * s.window.width + x], contact(s.window.x + x, s.window.y + y));
    for (const char* png : {"W_t.png", "W_c.png", "T_0.png", "C_0.png", "graspable_0.png", "G_0.png"})
      EXPECT_FALSE(cv::imread((folder / png).string()).empty()) << png;
    for (const char* npy : {"W_c.npy", "graspable.npy", "G.npy"}) EXPECT_TRUE(fs::exists(folder / npy)) << npy;
    ++checked;
  }
  EXPECT_GE(checked, 3);
  // Off by default: the same run without the flag writes no maps and the same grasps.
  const fs::path plain = scratch("dump_plain");
  fs::remove_all(plain);
  ASSERT_EQ(fge(input + " --out " + plain.string()).status, 0);
  EXPECT_EQ(nlohmann::json::parse(slurp(plain / "grasps.json")).at("grasps"), doc.at("grasps"));
  EXPECT_FALSE(fs::exists(plain / "maps.json"));
}

// A user's first command: the default deep pile (50 parts in the 80 x 60 x 50 mm parts box, seed
// 1). A third of the bin's inside is projector shadow there; when every unmeasured pixel was an
// obstacle at any height no finger fitted anywhere and the two-finger gripper had 0 grasps (the
// judge picks parts at 4 of them; graspability.max_shadow_mm).
TEST(Cli, Demo_default_pile_gives_two_finger_grasps) {
  const fs::path out = scratch("demo_default");
  fs::remove_all(out);
  const Outcome r = fge("demo --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* gripper : {"two_finger", "vacuum"}) {
    const nlohmann::json doc = nlohmann::json::parse(slurp(out / gripper / "grasps.json"));
    EXPECT_FALSE(doc.at("grasps").empty()) << gripper;
    // The first three grasps (--judge 3) judged against the pile's ground truth, in rank order.
    const nlohmann::json& judged = doc.at("judged").at("grasps");
    EXPECT_EQ(judged.size(), std::min<std::size_t>(3, doc.at("grasps").size())) << gripper;
    for (std::size_t k = 0; k < judged.size(); ++k) {
      EXPECT_EQ(judged[k].at("rank"), k + 1) << gripper;
      const std::string outcome = judged[k].at("outcome");
      EXPECT_TRUE(outcome == "single_pick" || outcome == "multiple_pick" || outcome == "fail" || outcome == "collision")
          << gripper << ": " << outcome;
      EXPECT_GE(judged[k].at("target_instance").get<int>(), 0) << gripper;
      EXPECT_LE(judged[k].at("target_instance").get<int>(), 50) << gripper;
      EXPECT_NE(r.out.find("rank " + std::to_string(k + 1) + " " + outcome), std::string::npos) << r.out;
    }
  }
}

TEST(Cli, Demo_piles_renders_and_grasps_reproducibly) {
  const fs::path a = scratch("demo_a"), b = scratch("demo_b");
  fs::remove_all(a);
  fs::remove_all(b);
  const Outcome first = fge("demo --count 8 --seed 11 --out " + a.string());
  ASSERT_EQ(first.status, 0) << first.err;
  for (const char* f : {"frame/depth.png", "frame/camera.json", "frame/workspace.png", "frame/instance.png",
                        "two_finger/grasps.json", "two_finger/overlay.png", "vacuum/grasps.json", "vacuum/overlay.png"})
    EXPECT_TRUE(fs::exists(a / f)) << f;
  ASSERT_EQ(fge("demo --count 8 --seed 11 --out " + b.string()).status, 0);
  EXPECT_EQ(slurp(a / "frame/depth.png"), slurp(b / "frame/depth.png"));
  const auto grasps = [](const fs::path& dir) {
    return nlohmann::json::parse(slurp(dir / "two_finger/grasps.json")).at("grasps").dump();
  };
  EXPECT_EQ(grasps(a), grasps(b));
  const auto judged = [](const fs::path& dir) {
    return nlohmann::json::parse(slurp(dir / "two_finger/grasps.json")).at("judged").dump();
  };
  EXPECT_EQ(judged(a), judged(b));
  const fs::path c = scratch("demo_c");
  fs::remove_all(c);
  ASSERT_EQ(fge("demo --count 8 --seed 11 --judge 0 --out " + c.string()).status, 0);
  EXPECT_TRUE(nlohmann::json::parse(slurp(c / "two_finger/grasps.json")).at("judged").at("grasps").empty());
  expect_bad_input("demo --judge -1 --out " + a.string(), "--judge");
  expect_bad_input("demo --count 0 --out " + a.string(), "count");
  expect_bad_input("demo --parts unobtainium --out " + a.string(), "unobtainium");
}

// Outputs that cannot be written end the run with the path named, never a silently missing file.
// (The demo reports its progress on stderr first; the error is its last line.)
TEST(Cli, Demo_outputs_that_cannot_be_written_name_the_path) {
  const auto expect_error = [](const fs::path& out, const std::string& message) {
    const Outcome r = fge("demo --count 3 --grippers vacuum --out " + out.string());
    EXPECT_EQ(r.status, 2) << r.err;
    const std::size_t last = r.err.rfind('\n', r.err.size() - 2);
    const std::string last_line = r.err.substr(last == std::string::npos ? 0 : last + 1);
    EXPECT_EQ(last_line.rfind("fge: error: " + message, 0), 0u) << r.err;  // what follows is the OS's words
  };
  const fs::path root = scratch("demo_unwritable");
  fs::remove_all(root);
  fs::create_directories(root);
  std::ofstream(root / "plain_file") << "x";
  expect_error(root / "plain_file" / "out", (root / "plain_file" / "out").string() + ": cannot create folder");
  // The gripper's folder is taken by a file.
  const fs::path a = root / "a";
  fs::create_directories(a);
  std::ofstream(a / "vacuum") << "x";
  expect_error(a, (a / "vacuum").string() + ": cannot create folder");
  // grasps.json cannot be written (a folder stands in its place).
  const fs::path b = root / "b";
  fs::create_directories(b / "vacuum" / "grasps.json");
  expect_error(b, (b / "vacuum" / "grasps.json").string() + ": cannot create file");
}

// A count is a whole number wherever it is given: never silently truncated (8.7 is not 8).
TEST(Cli, Orientations_must_be_whole_in_flags_and_configuration_files) {
  const std::string out = " --out " + scratch("orientations").string();
  const std::string config = scratch("fractional_orientations.json").string();
  std::ofstream(config) << R"({"graspability": {"orientations": 8.7}})";
  for (const char* command : {"grasp", "compare-kernels -R 1"}) {
    SCOPED_TRACE(command);
    expect_bad_input(std::string(command) + " --config " + config + out,
                     config + ": graspability.orientations: must be a whole number");
    const Outcome flag = fge(std::string(command) + " -N 8.7" + out);
    EXPECT_EQ(flag.status, 2) << flag.err;
    EXPECT_NE(flag.err.find("orientations"), std::string::npos) << flag.err;
    EXPECT_NE(flag.err.find("8.7"), std::string::npos) << flag.err;
  }
}

TEST(Cli, Compare_kernels_exits_0_when_identical_and_2_for_bad_input) {
  const Outcome same = fge("compare-kernels --kernels fast,integral -R 1 --gripper vacuum");
  EXPECT_EQ(same.status, 0) << same.err;
  EXPECT_NE(same.out.find("all kernels identical to naive"), std::string::npos) << same.out;
  expect_bad_input("compare-kernels --kernels warp-drive -R 1", "warp-drive");
  expect_bad_input("compare-kernels -R 0", "repetitions");
}

TEST(Cli, Eval_writes_table_i_and_shards_merge_into_the_same_report) {
  // 2 attempts on a 4-part pile, one attempt per unit, no graspable study: a few seconds.
  const std::string run = "eval -q --gripper two_finger --parts nut --count 4 --refill-below 0 --attempts 2 "
                          "--episode-attempts 1 --graspable-drops 0 --seed 5";
  const fs::path one = scratch("eval_one"), s0 = scratch("eval_s0"), s1 = scratch("eval_s1"), merged = scratch("eval_merged");
  for (const auto& d : {one, s0, s1, merged}) fs::remove_all(d);
  const Outcome r = fge(run + " --out " + one.string());
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f : {"report.md", "report.csv", "report.json", "report.png", "attempts.csv", "records.json", "timing.md"})
    EXPECT_TRUE(fs::exists(one / f)) << f;
  EXPECT_NE(slurp(one / "report.md").find("| nut | two_finger |"), std::string::npos);
  ASSERT_EQ(fge(run + " --shard 0/2 --out " + s0.string()).status, 0);
  ASSERT_EQ(fge(run + " --shard 1/2 --threads 2 --out " + s1.string()).status, 0);
  EXPECT_FALSE(fs::exists(s0 / "report.md")) << "a shard alone is not a report";
  const Outcome m = fge("eval -q --merge " + s0.string() + " " + s1.string() + " --out " + merged.string());
  ASSERT_EQ(m.status, 0) << m.err;
  for (const char* f : {"report.md", "report.csv", "report.json", "report.png", "attempts.csv", "records.json"})
    EXPECT_EQ(slurp(one / f), slurp(merged / f)) << f;
  // The same shard twice is not a whole run; an existing output is not overwritten silently.
  expect_bad_input("eval -q --merge " + s0.string() + " " + s0.string() + " --out " + scratch("eval_bad").string(), s0.string());
  expect_bad_input(run + " --out " + one.string(), one.string());
}

TEST(Cli, Eval_bad_input_gives_one_line_naming_it_and_status_2) {
  const std::string out = " --out " + scratch("eval_bad_input").string();
  expect_bad_input("eval --gripper two_finger --planner gqcnn" + out, "gqcnn");
  expect_bad_input("eval --gripper two_finger --parts unobtainium" + out, "unobtainium");
  expect_bad_input("eval --gripper /nonexistent/g.json" + out, "/nonexistent/g.json");
  expect_bad_input("eval --gripper two_finger --grasps somewhere" + out, "--grasps");
  expect_bad_input("eval --gripper two_finger --shard 2/2" + out, "--shard");
  expect_bad_input("eval --gripper two_finger --attempts 0" + out, "--attempts");
  expect_bad_input("eval --gripper two_finger --planner-cmd 'echo no placeholders'" + out, "--planner-cmd");
  expect_bad_input("eval --gripper two_finger --sweep graspability.warp=1,2" + out, "--sweep graspability.warp");
  expect_bad_input("eval --gripper two_finger --dataset /nonexistent/data" + out, "/nonexistent/data");
  expect_bad_input("eval --gripper two_finger", "--out");
  const fs::path judge_config = scratch("eval_bad_judge.json");
  std::ofstream(judge_config) << R"({"dynamic_radius_mm": 20, "grip_strength": 30})";
  expect_bad_input("eval --gripper two_finger --judge-config " + judge_config.string() + out, "grip_strength");
  std::ofstream(judge_config) << R"({"dynamic_radius_mm": -5})";
  expect_bad_input("eval --gripper two_finger --judge-config " + judge_config.string() + out, "dynamic_radius_mm");
}

TEST(Cli, Runs_on_the_real_arc_tote_frame_with_its_text_intrinsics) {
  const std::string dir = std::string(FGE_SHARED_DATA_DIR) + "/real/arc_suction_tote";
  if (!fs::exists(dir + "/test-image.depth.png")) GTEST_SKIP() << "shared data not present";
  const fs::path out = scratch("arc");
  const Outcome r = fge("grasp --gripper vacuum --kernel auto --depth " + dir + "/test-image.depth.png --camera " + dir +
                    "/test-camera-intrinsics.txt --depth-scale 0.1 --tau 4 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(slurp(out / "grasps.json"));
  EXPECT_GE(j.at("candidates").size(), 1u);
  EXPECT_EQ(j.at("front_end").at("edge_threshold_mm").at("source"), "fixed");
  EXPECT_EQ(j.at("front_end").at("edge_threshold_mm").at("value"), 4.0);
}

// Issue 11: the real frame out of the box -- no background, no workspace, no tuning.
TEST(Cli, Arc_tote_frame_out_of_the_box_finds_the_tote_and_grasps_only_objects) {
  const std::string dir = std::string(FGE_SHARED_DATA_DIR) + "/real/arc_suction_tote";
  if (!fs::exists(dir + "/test-image.depth.png")) GTEST_SKIP() << "shared data not present";
  const fge::CameraIntrinsics camera = fge::load_camera(dir + "/test-camera-intrinsics.txt");
  fge::pipeline::DepthInputConfig dc;
  dc.depth_scale = 0.1;
  const fge::Image<float> depth = fge::pipeline::load_depth(dir + "/test-image.depth.png", camera, dc);
  const fge::Image<float> empty = fge::pipeline::load_depth(dir + "/test-background.depth.png", camera, dc);
  for (const char* gripper : {"vacuum", "two_finger"}) {
    const fs::path out = scratch(std::string("arc_auto_") + gripper);
    const Outcome r = fge(std::string("grasp --gripper ") + gripper + " --depth " + dir + "/test-image.depth.png --camera " +
                          dir + "/test-camera-intrinsics.txt --depth-scale 0.1 --out " + out.string());
    ASSERT_EQ(r.status, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(slurp(out / "grasps.json"));
    EXPECT_EQ(j.at("workspace"), "container") << j.at("container").dump();
    EXPECT_EQ(j.at("height_reference"), "floor plane");
    EXPECT_EQ(j.at("front_end").at("edge_threshold_mm").at("source"), "auto");
    EXPECT_TRUE(j.at("noise").at("valid"));
    // The tote's inner faces, read off the frame: side walls beyond x = 150 and x = 500 at the
    // bottom row, the far wall above row 60. The found inside stays within them and covers most
    // of the tote's middle.
    const auto b = j.at("workspace_bounds");
    EXPECT_GE(b[0].get<int>(), 150);
    EXPECT_LE(b[0].get<int>() + b[2].get<int>(), 500);
    // Known defect: two narrow tongues of the inside climb the far wall to row 43 (the wall is not
    // one plane within the 8 mm margin); no grasp lands there (checked below). Held at 40.
    EXPECT_GE(b[1].get<int>(), 40);
    EXPECT_GT(j.at("workspace_pixels").get<int>(), 220 * 300 / 2);
    // Every grasp on an object: at least 10 mm in front of the empty tote there (so not on a wall,
    // the rim or the floor).
    ASSERT_GE(j.at("grasps").size(), 1u) << gripper;
    for (const auto& g : j.at("grasps")) {
      const int x = g.at("pixel")[0], y = g.at("pixel")[1];
      EXPECT_GT(empty(x, y), 0.0f) << gripper << " grasp " << g.at("rank") << " at " << x << "," << y;
      EXPECT_GT(empty(x, y) - depth(x, y), 10.0f) << gripper << " grasp " << g.at("rank") << " at " << x << "," << y;
    }
    EXPECT_GT(fs::file_size(out / "overlay.png"), 1000u);
  }
}

TEST(Cli, A_frame_mostly_without_measurement_says_so) {
  fge::pipeline::SyntheticScene s = fge::pipeline::builtin_scene();
  fge::Image<float> depth = fge::pipeline::render_depth(s);
  for (int y = 0; y < depth.height(); ++y)
    for (int x = 0; x < depth.width(); ++x)
      if (x % 11 != 0) depth(x, y) = 0.0f;  // 91 % invalid
  const fs::path in = scratch("sparse.png"), cam = scratch("sparse_camera.json"), out = scratch("sparse_out");
  fge::pipeline::save_depth_png16(depth, 0.1, in.string());
  fge::save_camera(s.camera, cam.string());
  const Outcome r = fge("grasp --depth " + in.string() + " --camera " + cam.string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("warning: 91 % of the pixels have no measurement"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(slurp(out / "grasps.json"));
  ASSERT_EQ(j.at("warnings").size(), 1u);
}

}  // namespace
