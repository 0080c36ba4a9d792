#pragma once
// Proof of identical results (issue 3, ALGORITHM.md sections 4-5): every kernel must give the
// count maps T_i, C_i of `naive` integer for integer, the decisions decision for decision, and
// therefore the same ranked grasps, scores bit for bit. compare_kernels checks all three levels
// on one depth map and times each kernel's whole pipeline against `naive` in the same run.
//
//   level 1, raw outputs: for every candidate of the naive run, the thresholded images W_t and
//            W_c (eq. 8-9) are re-derived exactly as the pipeline does, and each kernel's counts
//            (if it computes counts) and decisions (thresholds the pipeline uses: the gripper's
//            contact_threshold per orientation, 1 for collision) are compared pixel by pixel;
//   level 2, candidates: each candidate's best pose (found, score, pixel, orientation, map);
//   level 3, ranked grasps: every field of every grasp, doubles compared bit for bit.
//
// A mismatch is reported, never thrown: the report names the first differing value precisely.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "fge/core/camera.h"
#include "fge/core/image.h"
#include "fge/kernels/kernel.h"
#include "fge/pipeline/pipeline.h"

namespace fge::analysis {

struct CompareOptions {
  // Pipeline runs per kernel; the median time is reported. Runs alternate between kernels so a
  // slow phase of a shared machine hits all of them alike. Every run's result is compared.
  int repetitions = 5;
  // Level 1 (raw count and decision maps per candidate); level 2 and 3 always run.
  bool check_raw_outputs = true;
  // Pixels outside a candidate's window start as this seed's 0/1 noise (later: the previous
  // candidate's thresholds, as in the pipeline): a kernel that reads them is caught.
  std::uint64_t stale_pixel_seed = 0x5eed;
  pipeline::HandEyeCalibration calibration{};
  Image<std::uint8_t> workspace_mask{};  // empty = config.segmentation.workspace or the whole image
};

// One difference between a kernel and `naive`.
struct Mismatch {
  // "error" (the kernel threw), "contact counts", "contact decisions", "collision counts",
  // "collision decisions", "candidates", "grasps", "repeatability" (naive differed from itself).
  std::string stage;
  int repetition = 0;   // which pipeline run, from 0 (candidates, grasps; JSON "run" counts from 1)
  int candidate = -1;   // candidate id
  int orientation = -1; // i
  int rank = -1;        // grasps: rank of the differing grasp (1 = best)
  std::string field;    // candidates / grasps: the differing field
  int x = -1, y = -1;   // image pixel (raw outputs, graspable maps)
  std::string value;    // the kernel's value, as text
  std::string reference;// naive's value
  std::int64_t differing = 0;  // raw outputs: differing pixels of that map
  std::int64_t compared = 0;   // raw outputs: pixels of that map
  std::string message;  // one line for a developer, all of the above in words
};

struct KernelComparison {
  std::string kernel;
  std::string description;
  bool computes_counts = true;
  bool reference = false;      // this is `naive`
  // false for an injected kernel the registry does not know: run_pipeline picks kernels by name,
  // so only the raw outputs (level 1) can be checked, and no time is measured.
  bool ran_pipeline = true;
  bool identical = true;       // no mismatch at any level checked
  std::string error;           // the fge::Error a kernel threw (then identical = false)
  std::int64_t count_maps = 0, decision_maps = 0, pixels_compared = 0;  // level 1 work done
  std::size_t grasps = 0;      // ranked grasps of its first run
  // The first mismatch of each stage, most fundamental first (raw outputs explain grasps).
  std::vector<Mismatch> mismatches;
  std::vector<double> total_ms;         // whole pipeline, one per repetition
  std::vector<double> graspability_ms;  // its graspability stage (where kernels run)
  std::optional<double> median_ms, median_graspability_ms;
  // naive's median over this kernel's median (the benchmarks' x_naive: > 1 = faster).
  std::optional<double> x_naive;
  // The same for the graspability stage alone (the rest of the pipeline does not depend on the kernel).
  std::optional<double> x_naive_graspability;

  const Mismatch* first_mismatch() const { return mismatches.empty() ? nullptr : &mismatches.front(); }
};

struct CompareReport {
  Size image_size;
  double pitch_mm = 0.0;
  int orientations = 0;
  std::string gripper;
  std::size_t candidates = 0;  // of the naive run
  std::size_t grasps = 0;      // of the naive run
  int repetitions = 0;
  bool raw_outputs_checked = true;
  pipeline::PipelineConfig config;
  std::vector<KernelComparison> kernels;  // naive first

  bool all_identical() const;
  // The first mismatch over all kernels in report order, or nullptr.
  const Mismatch* first_mismatch() const;
};

// Levels 2 and 3 alone: the first difference of `result` from `reference` (candidates first, then
// ranked grasps; every field, doubles bit for bit), or nothing. `kernel` names `result` in the message.
std::optional<Mismatch> compare_results(const pipeline::PipelineResult& result, const pipeline::PipelineResult& reference,
                                        const std::string& kernel);

nlohmann::json to_json(const Mismatch& m);
nlohmann::json to_json(const KernelComparison& k);
nlohmann::json to_json(const CompareReport& r);

// Runs the whole pipeline once per kernel per repetition and compares everything with `naive`
// (added first when absent). Kernels by name: empty = every registered kernel.
// Throws fge::Error for bad input (unknown or repeated kernel names, repetitions < 1, or anything
// run_pipeline rejects with `naive`); a kernel's own fge::Error is reported, not thrown.
CompareReport compare_kernels(const Image<float>& depth_mm, const CameraIntrinsics& camera,
                              const pipeline::GripperDescription& gripper, const pipeline::PipelineConfig& config,
                              const std::vector<std::string>& kernel_names, const CompareOptions& options = {});

// The same for kernel objects, so tests can inject one. A kernel that is not the registry's
// entry of its name is checked at level 1 only (see KernelComparison::ran_pipeline).
CompareReport compare_kernels(const Image<float>& depth_mm, const CameraIntrinsics& camera,
                              const pipeline::GripperDescription& gripper, const pipeline::PipelineConfig& config,
                              const std::vector<const kernels::Kernel*>& kernels, const CompareOptions& options = {});

}  // namespace fge::analysis
