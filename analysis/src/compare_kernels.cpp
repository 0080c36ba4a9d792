#include "fge/analysis/compare_kernels.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <memory>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/core/stats.h"
#include "fge/kernels/registry.h"

namespace fge::analysis {
namespace {

using pipeline::CandidateGrasp;
using pipeline::Grasp;
using pipeline::PipelineResult;

// Bit for bit: 0.0 and -0.0 differ, a NaN equals only the same NaN.
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::string text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Two doubles that print alike but differ get their bit patterns shown too.
std::pair<std::string, std::string> texts(double a, double b) {
  std::string ta = text(a), tb = text(b);
  if (ta == tb) {
    std::uint64_t ua, ub;
    std::memcpy(&ua, &a, 8);
    std::memcpy(&ub, &b, 8);
    char buf[32];
    std::snprintf(buf, sizeof buf, " (0x%016" PRIx64 ")", ua);
    ta += buf;
    std::snprintf(buf, sizeof buf, " (0x%016" PRIx64 ")", ub);
    tb += buf;
  }
  return {ta, tb};
}

std::string rect_text(Rect r) {
  return std::to_string(r.x) + "," + std::to_string(r.y) + " " + std::to_string(r.width) + "x" +
         std::to_string(r.height);
}

// Finds the first differing field of two records; `note` collects (field, value, reference).
struct FieldDiff {
  bool found = false;
  std::string field, value, reference;
  void num(const char* name, double a, double b) {
    if (found || same_bits(a, b)) return;
    auto [ta, tb] = texts(a, b);
    *this = {true, name, ta, tb};
  }
  void integer(const char* name, long long a, long long b) {
    if (found || a == b) return;
    *this = {true, name, std::to_string(a), std::to_string(b)};
  }
  void str(const char* name, const std::string& a, const std::string& b) {
    if (found || a == b) return;
    *this = {true, name, "\"" + a + "\"", "\"" + b + "\""};
  }
};

FieldDiff diff_grasp(const Grasp& a, const Grasp& b) {
  FieldDiff d;
  d.integer("rank", a.rank, b.rank);
  d.num("score", a.score, b.score);
  d.integer("x", a.x, b.x);
  d.integer("y", a.y, b.y);
  d.integer("orientation", a.orientation, b.orientation);
  d.num("theta", a.theta, b.theta);
  d.integer("candidate", a.candidate, b.candidate);
  d.num("depth_mm", a.depth_mm, b.depth_mm);
  d.str("depth_source", a.depth_source, b.depth_source);
  d.num("depth_below_surface_mm", a.depth_below_surface_mm, b.depth_below_surface_mm);
  static const char* sensor[] = {"pose.sensor_mm.x", "pose.sensor_mm.y", "pose.sensor_mm.z"};
  static const char* world[] = {"pose.world_mm.x", "pose.world_mm.y", "pose.world_mm.z"};
  for (int k = 0; k < 3; ++k) d.num(sensor[k], a.pose.sensor_mm[k], b.pose.sensor_mm[k]);
  for (int k = 0; k < 3; ++k) d.num(world[k], a.pose.world_mm[k], b.pose.world_mm[k]);
  static const char* rotation[] = {"pose.world_rotation(0,0)", "pose.world_rotation(0,1)", "pose.world_rotation(0,2)",
                                   "pose.world_rotation(1,0)", "pose.world_rotation(1,1)", "pose.world_rotation(1,2)",
                                   "pose.world_rotation(2,0)", "pose.world_rotation(2,1)", "pose.world_rotation(2,2)"};
  for (int k = 0; k < 9; ++k) d.num(rotation[k], a.pose.world_rotation(k / 3, k % 3), b.pose.world_rotation(k / 3, k % 3));
  d.num("pose.yaw_rad", a.pose.yaw_rad, b.pose.yaw_rad);
  return d;
}

// Also locates the first differing pixel of the "graspable anywhere" maps, in image coordinates.
FieldDiff diff_candidate(const CandidateGrasp& a, const CandidateGrasp& b, int& px, int& py) {
  FieldDiff d;
  d.integer("candidate", a.candidate, b.candidate);
  d.integer("found", a.found, b.found);
  d.str("skipped", a.skipped, b.skipped);
  d.num("score", a.score, b.score);
  d.integer("x", a.x, b.x);
  d.integer("y", a.y, b.y);
  d.integer("orientation", a.orientation, b.orientation);
  d.num("theta", a.theta, b.theta);
  d.num("depth_below_surface_mm", a.depth_below_surface_mm, b.depth_below_surface_mm);
  if (!d.found && !(a.roi == b.roi)) d = {true, "roi", rect_text(a.roi), rect_text(b.roi)};
  if (!d.found && a.graspable.size() != b.graspable.size())
    d = {true, "graspable (map size)", std::to_string(a.graspable.width()) + "x" + std::to_string(a.graspable.height()),
         std::to_string(b.graspable.width()) + "x" + std::to_string(b.graspable.height())};
  if (!d.found && a.graspable.pixels() != b.graspable.pixels()) {
    for (int y = 0; y < a.graspable.height() && !d.found; ++y)
      for (int x = 0; x < a.graspable.width() && !d.found; ++x)
        if (a.graspable(x, y) != b.graspable(x, y)) {
          px = a.roi.x + x;
          py = a.roi.y + y;
          d = {true, "graspable", std::to_string(a.graspable(x, y)), std::to_string(b.graspable(x, y))};
        }
  }
  return d;
}

// Levels 2 and 3: candidates, then ranked grasps, of one run against the reference run.
std::optional<Mismatch> compare_run(const PipelineResult& run, const PipelineResult& ref, const std::string& who,
                                        const std::string& stage_prefix, int repetition, bool grasps_stage) {
  Mismatch m;
  m.repetition = repetition;
  const std::string in_run = " (run " + std::to_string(repetition + 1) + ")";
  if (!grasps_stage) {
    m.stage = stage_prefix.empty() ? "candidates" : stage_prefix;
    if (run.candidates.size() != ref.candidates.size()) {
      m.field = "count";
      m.value = std::to_string(run.candidates.size());
      m.reference = std::to_string(ref.candidates.size());
      m.message = "kernel " + who + ": " + m.value + " candidates evaluated, naive " + m.reference + in_run;
      return m;
    }
    for (std::size_t k = 0; k < ref.candidates.size(); ++k) {
      int px = -1, py = -1;
      const FieldDiff d = diff_candidate(run.candidates[k], ref.candidates[k], px, py);
      if (!d.found) continue;
      m.candidate = ref.candidates[k].candidate;
      m.field = d.field;
      m.value = d.value;
      m.reference = d.reference;
      m.x = px;
      m.y = py;
      m.message = "kernel " + who + ": candidate " + std::to_string(m.candidate) + " field " + d.field +
                  (px >= 0 ? " at pixel (x " + std::to_string(px) + ", y " + std::to_string(py) + ")" : "") + " is " +
                  d.value + ", naive " + d.reference + in_run;
      return m;
    }
    return std::nullopt;
  }
  m.stage = stage_prefix.empty() ? "grasps" : stage_prefix;
  if (run.grasps.size() != ref.grasps.size()) {
    m.field = "count";
    m.value = std::to_string(run.grasps.size());
    m.reference = std::to_string(ref.grasps.size());
    m.message = "kernel " + who + ": " + m.value + " ranked grasps, naive " + m.reference + in_run;
    return m;
  }
  for (std::size_t k = 0; k < ref.grasps.size(); ++k) {
    const FieldDiff d = diff_grasp(run.grasps[k], ref.grasps[k]);
    if (!d.found) continue;
    m.rank = static_cast<int>(k) + 1;
    m.candidate = ref.grasps[k].candidate;
    m.field = d.field;
    m.value = d.value;
    m.reference = d.reference;
    m.message = "kernel " + who + ": grasp rank " + std::to_string(m.rank) + " (naive's candidate " +
                std::to_string(m.candidate) + ") field " + d.field + " is " + d.value + ", naive " + d.reference + in_run;
    return m;
  }
  return std::nullopt;
}

// 0/1 noise from a counter-based hash (splitmix64), so a run is the same on any machine.
void fill_noise(Image<std::uint8_t>& image, std::uint64_t seed) {
  std::uint64_t k = seed;
  for (auto& p : image.pixels()) {
    std::uint64_t z = (k += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    p = static_cast<std::uint8_t>((z ^ (z >> 31)) & 1);
  }
}

// Compares one orientation's map; fills `m` with the first differing pixel (raster order).
template <class T>
bool diff_map(const Image<T>& value, const Image<T>& reference, Rect roi, Mismatch& m) {
  if (value.size() != reference.size()) {
    m.field = "map size";
    m.value = std::to_string(value.width()) + "x" + std::to_string(value.height());
    m.reference = std::to_string(reference.width()) + "x" + std::to_string(reference.height());
    return true;
  }
  if (value.pixels() == reference.pixels()) return false;
  m.compared = static_cast<std::int64_t>(reference.pixels().size());
  for (int y = 0; y < reference.height(); ++y)
    for (int x = 0; x < reference.width(); ++x)
      if (value(x, y) != reference(x, y)) {
        if (m.differing++ == 0) {
          m.x = roi.x + x;
          m.y = roi.y + y;
          m.value = std::to_string(value(x, y));
          m.reference = std::to_string(reference(x, y));
        }
      }
  return true;
}

struct RawOutputs {
  std::vector<Image<std::int32_t>> counts;
  std::vector<Image<std::uint8_t>> decisions;
};

// A kernel under level-1 check: its prepared masks and where its findings go.
struct RawCheck {
  const kernels::Kernel* kernel = nullptr;
  KernelComparison* report = nullptr;
  std::unique_ptr<kernels::PreparedKernel> contact, collision;
  std::optional<Mismatch> mismatch;
  bool stopped = false;  // after an error or the first mismatch
  RawOutputs out;
};

// One region (contact or collision) of one candidate, counts then decisions, against naive.
void check_region(RawCheck& rc, kernels::PreparedKernel& prepared, const RawOutputs& ref, const Image<std::uint8_t>& image,
                  Rect roi, std::uint8_t border, const std::vector<std::int32_t>& thresholds, const char* region,
                  int candidate, const kernels::Mask* masks) {
  const std::string who = std::string(rc.kernel->name());
  const std::size_t n = thresholds.size();
  auto report = [&](Mismatch m, const std::string& stage, int i, std::int32_t threshold) {
    m.stage = stage;
    m.candidate = candidate;
    m.orientation = i;
    const char* symbol = std::strcmp(region, "contact") == 0 ? "T" : "C";
    m.message = "kernel " + who + ": " + stage + " differ from naive at candidate " + std::to_string(candidate) +
                ", orientation " + std::to_string(i);
    if (m.field == "map size") {
      m.message += ": map is " + m.value + ", naive " + m.reference + " (roi " + rect_text(roi) + ")";
    } else {
      m.message += ", pixel (x " + std::to_string(m.x) + ", y " + std::to_string(m.y) + "): " +
                   (stage.ends_with("counts") ? std::string(symbol) + "_" + std::to_string(i) + " = "
                                              : std::string(symbol) + "_" + std::to_string(i) + " >= " +
                                                    std::to_string(threshold) + " is ") +
                   m.value + ", naive " + m.reference + "; " + std::to_string(m.differing) + " of " +
                   std::to_string(m.compared) + " pixels of this map differ (roi " + rect_text(roi) + ", border " +
                   std::to_string(border) + ", mask " + std::to_string(masks[i].width()) + "x" +
                   std::to_string(masks[i].height()) + ")";
    }
    rc.mismatch = m;
    rc.stopped = true;
  };
  if (rc.kernel->computes_counts()) {
    rc.out.counts.resize(n);
    prepared.count(image.view(), roi, border, rc.out.counts);
    rc.report->count_maps += static_cast<std::int64_t>(n);
    for (std::size_t i = 0; i < n; ++i) {
      rc.report->pixels_compared += static_cast<std::int64_t>(roi.width) * roi.height;
      Mismatch m;
      if (diff_map(rc.out.counts[i], ref.counts[i], roi, m)) return report(m, std::string(region) + " counts", int(i), 0);
    }
  }
  rc.out.decisions.resize(n);
  prepared.decide(image.view(), roi, border, thresholds, rc.out.decisions);
  rc.report->decision_maps += static_cast<std::int64_t>(n);
  for (std::size_t i = 0; i < n; ++i) {
    rc.report->pixels_compared += static_cast<std::int64_t>(roi.width) * roi.height;
    Mismatch m;
    if (diff_map(rc.out.decisions[i], ref.decisions[i], roi, m))
      return report(m, std::string(region) + " decisions", int(i), thresholds[i]);
  }
}

// naive's decisions from its counts (what its decide() does, without counting twice).
void decide_from_counts(RawOutputs& ref, const std::vector<std::int32_t>& thresholds) {
  ref.decisions.resize(ref.counts.size());
  for (std::size_t i = 0; i < ref.counts.size(); ++i) {
    const Image<std::int32_t>& c = ref.counts[i];
    Image<std::uint8_t>& d = ref.decisions[i];
    d.resize(c.width(), c.height());
    for (std::size_t k = 0; k < c.pixels().size(); ++k) d.data()[k] = c.data()[k] >= thresholds[i] ? 1 : 0;
  }
}

// Level 1 over every candidate of the reference run.
void check_raw_outputs(const PipelineResult& ref, const pipeline::PipelineConfig& config, const CompareOptions& options,
                       std::vector<RawCheck>& checks) {
  const pipeline::GripperModel& gripper = ref.gripper;
  const Size size = ref.height_map.height.size();
  const bool collision = pipeline::counts_collision(gripper);
  kernels::KernelOptions kernel_options;
  kernel_options.threads = config.graspability.kernel_threads;

  const kernels::Kernel& naive = kernels::find_kernel("naive");
  auto naive_contact = naive.prepare(gripper.contact, size, kernel_options);
  auto naive_collision = collision ? naive.prepare(gripper.collision, size, kernel_options) : nullptr;
  for (RawCheck& rc : checks) {
    try {
      rc.contact = rc.kernel->prepare(gripper.contact, size, kernel_options);
      if (collision) rc.collision = rc.kernel->prepare(gripper.collision, size, kernel_options);
    } catch (const Error& e) {
      rc.report->error = e.what();
      rc.stopped = true;
    }
  }

  Image<std::uint8_t> contact_image(size.width, size.height), collision_image(size.width, size.height);
  fill_noise(contact_image, options.stale_pixel_seed);
  fill_noise(collision_image, options.stale_pixel_seed + 1);
  const std::vector<std::int32_t> ones(gripper.orientations(), 1);
  const std::uint8_t collision_border = config.graspability.border_is_collision ? 1 : 0;
  RawOutputs ref_contact, ref_collision;

  for (const pipeline::Candidate& c : ref.segmentation.candidates) {
    // The pipeline's own derivation of the windows and thresholds (a skipped vacuum candidate is
    // still checked).
    const pipeline::CandidateSearch w = pipeline::candidate_search(c, gripper, size, config.graspability);
    // eq. 8-9 over the window only, as the pipeline (other pixels stay stale).
    pipeline::threshold_contact(ref.height_map, w.surface_height_mm, w.window, contact_image);
    ref_contact.counts.resize(gripper.orientations());
    naive_contact->count(contact_image.view(), w.roi, 0, ref_contact.counts);
    // The thresholds the pipeline decides with (contact_min_share included, per candidate).
    decide_from_counts(ref_contact, w.contact_threshold);
    if (collision) {
      pipeline::threshold_collision(ref.height_map, w.surface_height_mm - w.depth_below_surface_mm,
                                    config.graspability.invalid_is_collision, w.max_shadow_px, w.window, collision_image);
      ref_collision.counts.resize(gripper.orientations());
      naive_collision->count(collision_image.view(), w.roi, collision_border, ref_collision.counts);
      decide_from_counts(ref_collision, ones);
    }
    for (RawCheck& rc : checks) {
      if (rc.stopped) continue;
      try {
        check_region(rc, *rc.contact, ref_contact, contact_image, w.roi, 0, w.contact_threshold, "contact", c.id,
                     gripper.contact.data());
        if (collision && !rc.stopped)
          check_region(rc, *rc.collision, ref_collision, collision_image, w.roi, collision_border, ones, "collision",
                       c.id, gripper.collision.data());
      } catch (const Error& e) {
        rc.report->error = "candidate " + std::to_string(c.id) + ": " + e.what();
        rc.stopped = true;
      }
    }
  }
}

// naive first, then the others in the order given; no repeats.
std::vector<const kernels::Kernel*> with_reference(const std::vector<const kernels::Kernel*>& given) {
  const kernels::Kernel* naive = &kernels::find_kernel("naive");
  std::vector<const kernels::Kernel*> out{naive};
  for (const kernels::Kernel* k : given) {
    if (!k) throw Error("kernels", "null kernel in the list");
    if (k == naive) continue;
    if (k->name() == "naive") throw Error("kernels", "an injected kernel may not be named naive (the reference)");
    for (const kernels::Kernel* seen : out)
      if (seen->name() == k->name()) throw Error("--kernels", "kernel " + std::string(k->name()) + " listed twice");
    out.push_back(k);
  }
  return out;
}

bool is_registered(const kernels::Kernel* k) {
  for (const kernels::Kernel* r : kernels::all_kernels())
    if (r == k) return true;
  return false;
}

}  // namespace

std::optional<Mismatch> compare_results(const PipelineResult& result, const PipelineResult& reference,
                                        const std::string& kernel) {
  if (auto m = compare_run(result, reference, kernel, "", 0, false)) return m;
  return compare_run(result, reference, kernel, "", 0, true);
}

bool CompareReport::all_identical() const {
  return std::all_of(kernels.begin(), kernels.end(), [](const KernelComparison& k) { return k.identical; });
}

const Mismatch* CompareReport::first_mismatch() const {
  for (const KernelComparison& k : kernels)
    if (const Mismatch* m = k.first_mismatch()) return m;
  return nullptr;
}

CompareReport compare_kernels(const Image<float>& depth_mm, const CameraIntrinsics& camera,
                              const pipeline::GripperDescription& gripper, const pipeline::PipelineConfig& config,
                              const std::vector<std::string>& kernel_names, const CompareOptions& options) {
  std::vector<std::string> names = kernel_names.empty() ? kernels::kernel_names() : kernel_names;
  std::vector<const kernels::Kernel*> list;
  for (const std::string& name : names) {
    const kernels::Kernel* k = &kernels::find_kernel(name);  // throws, listing the known names
    if (std::find(list.begin(), list.end(), k) != list.end()) throw Error("--kernels", "kernel " + name + " listed twice");
    list.push_back(k);
  }
  return compare_kernels(depth_mm, camera, gripper, config, list, options);
}

CompareReport compare_kernels(const Image<float>& depth_mm, const CameraIntrinsics& camera,
                              const pipeline::GripperDescription& gripper, const pipeline::PipelineConfig& config,
                              const std::vector<const kernels::Kernel*>& kernel_list, const CompareOptions& options) {
  if (options.repetitions < 1) throw Error("--repetitions", "must be at least 1, got " + std::to_string(options.repetitions));
  if (options.repetitions > 1000) throw Error("--repetitions", "must be at most 1000");
  const std::vector<const kernels::Kernel*> list = with_reference(kernel_list);

  CompareReport report;
  report.repetitions = options.repetitions;
  report.raw_outputs_checked = options.check_raw_outputs;
  report.config = config;
  report.kernels.resize(list.size());
  for (std::size_t k = 0; k < list.size(); ++k) {
    KernelComparison& kc = report.kernels[k];
    kc.kernel = std::string(list[k]->name());
    kc.description = std::string(list[k]->description());
    kc.computes_counts = list[k]->computes_counts();
    kc.reference = k == 0;
    kc.ran_pipeline = is_registered(list[k]);
  }

  // Levels 2 and 3, and the timing: rounds of one run per kernel, naive first in each round.
  PipelineResult reference;
  std::vector<std::optional<Mismatch>> candidate_mismatch(list.size()), grasp_mismatch(list.size());
  for (int rep = 0; rep < options.repetitions; ++rep) {
    for (std::size_t k = 0; k < list.size(); ++k) {
      KernelComparison& kc = report.kernels[k];
      if (!kc.ran_pipeline || !kc.error.empty()) continue;
      pipeline::PipelineConfig run_config = config;
      run_config.graspability.kernel = kc.kernel;
      PipelineResult result;
      try {
        result = pipeline::run_pipeline(depth_mm, camera, gripper, run_config, options.calibration, options.workspace_mask);
      } catch (const Error& e) {
        if (kc.reference) throw;  // naive failing means the input is bad
        kc.error = e.what();
        continue;
      }
      kc.total_ms.push_back(result.times.total_ms);
      kc.graspability_ms.push_back(result.times.graspability_ms);
      if (rep == 0) kc.grasps = result.grasps.size();
      if (kc.reference && rep == 0) {
        reference = std::move(result);
        continue;
      }
      // naive against itself: a run that differs means something is not deterministic.
      const std::string prefix = kc.reference ? "repeatability" : "";
      if (!candidate_mismatch[k]) candidate_mismatch[k] = compare_run(result, reference, kc.kernel, prefix, rep, false);
      if (!grasp_mismatch[k]) grasp_mismatch[k] = compare_run(result, reference, kc.kernel, prefix, rep, true);
    }
  }
  report.image_size = depth_mm.size();
  report.pitch_mm = reference.pitch_mm;
  report.orientations = reference.gripper.orientations();
  report.gripper = gripper.name;
  report.candidates = reference.segmentation.candidates.size();
  report.grasps = reference.grasps.size();

  // Level 1: every kernel but naive itself.
  std::vector<RawCheck> checks;
  if (options.check_raw_outputs) {
    for (std::size_t k = 1; k < list.size(); ++k)
      if (report.kernels[k].error.empty()) {
        RawCheck& rc = checks.emplace_back();
        rc.kernel = list[k];
        rc.report = &report.kernels[k];
      }
    check_raw_outputs(reference, config, options, checks);
  }

  const bool have_naive_time = !report.kernels[0].total_ms.empty();
  const double naive_median = have_naive_time ? median(report.kernels[0].total_ms) : 0.0;
  const double naive_graspability = have_naive_time ? median(report.kernels[0].graspability_ms) : 0.0;
  for (std::size_t k = 0; k < list.size(); ++k) {
    KernelComparison& kc = report.kernels[k];
    if (!kc.error.empty()) {
      Mismatch m;
      m.stage = "error";
      m.value = kc.error;
      m.message = "kernel " + kc.kernel + " failed: " + kc.error;
      kc.mismatches.push_back(m);
    }
    for (const RawCheck& rc : checks)
      if (rc.report == &kc && rc.mismatch) kc.mismatches.push_back(*rc.mismatch);
    if (candidate_mismatch[k]) kc.mismatches.push_back(*candidate_mismatch[k]);
    if (grasp_mismatch[k]) kc.mismatches.push_back(*grasp_mismatch[k]);
    kc.identical = kc.mismatches.empty();
    if (!kc.total_ms.empty()) {
      kc.median_ms = median(kc.total_ms);
      kc.median_graspability_ms = median(kc.graspability_ms);
      if (have_naive_time && *kc.median_ms > 0) kc.x_naive = naive_median / *kc.median_ms;
      if (have_naive_time && *kc.median_graspability_ms > 0)
        kc.x_naive_graspability = naive_graspability / *kc.median_graspability_ms;
    }
  }
  return report;
}

nlohmann::json to_json(const Mismatch& m) {
  nlohmann::json j{{"stage", m.stage}, {"message", m.message}};
  // 1-based, as in the message.
  if (m.stage == "candidates" || m.stage == "grasps" || m.stage == "repeatability") j["run"] = m.repetition + 1;
  if (m.candidate >= 0) j["candidate"] = m.candidate;
  if (m.orientation >= 0) j["orientation"] = m.orientation;
  if (m.rank >= 0) j["rank"] = m.rank;
  if (!m.field.empty()) j["field"] = m.field;
  if (m.x >= 0) j["pixel"] = {m.x, m.y};
  if (!m.value.empty()) j["value"] = m.value;
  if (!m.reference.empty()) j["naive"] = m.reference;
  if (m.compared > 0) {
    j["differing_pixels"] = m.differing;
    j["map_pixels"] = m.compared;
  }
  return j;
}

nlohmann::json to_json(const KernelComparison& k) {
  nlohmann::json mismatches = nlohmann::json::array();
  for (const Mismatch& m : k.mismatches) mismatches.push_back(to_json(m));
  return {{"kernel", k.kernel},
          {"description", k.description},
          {"computes_counts", k.computes_counts},
          {"reference", k.reference},
          {"ran_pipeline", k.ran_pipeline},
          {"identical", k.identical},
          {"error", k.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(k.error)},
          {"count_maps_compared", k.count_maps},
          {"decision_maps_compared", k.decision_maps},
          {"pixels_compared", k.pixels_compared},
          {"grasps", k.grasps},
          {"first_mismatch", k.mismatches.empty() ? nlohmann::json(nullptr) : to_json(k.mismatches.front())},
          {"mismatches", mismatches},
          {"total_ms", k.total_ms},
          {"graspability_ms", k.graspability_ms},
          {"median_ms", json::or_null(k.median_ms)},
          {"median_graspability_ms", json::or_null(k.median_graspability_ms)},
          {"x_naive", json::or_null(k.x_naive)},
          {"x_naive_graspability", json::or_null(k.x_naive_graspability)}};
}

nlohmann::json to_json(const CompareReport& r) {
  nlohmann::json kernels = nlohmann::json::array();
  for (const KernelComparison& k : r.kernels) kernels.push_back(to_json(k));
  const Mismatch* first = r.first_mismatch();
  return {{"image_size", {r.image_size.width, r.image_size.height}},
          {"pitch_mm", r.pitch_mm},
          {"orientations", r.orientations},
          {"gripper", r.gripper},
          {"candidates", r.candidates},
          {"grasps", r.grasps},
          {"repetitions", r.repetitions},
          {"raw_outputs_checked", r.raw_outputs_checked},
          {"config", pipeline::to_json(r.config)},
          {"all_identical", r.all_identical()},
          {"first_mismatch", first ? to_json(*first) : nlohmann::json(nullptr)},
          {"kernels", kernels}};
}

}  // namespace fge::analysis
