#pragma once
// Per-candidate thresholds (paper eq. 8-9), counts through a kernel (eq. 10-11), graspability
// (eq. 12), the target functions (eq. 13-14) and the peak search with the tie rule
// (ALGORITHM.md sections 3, 5, 6). The stages one by one: graspability_stages.h.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "fge/core/image.h"
#include "fge/kernels/kernel.h"
#include "fge/pipeline/graspability_stages.h"
#include "fge/pipeline/gripper.h"
#include "fge/pipeline/height_map.h"
#include "fge/pipeline/segmentation.h"

namespace fge::pipeline {

// What GraspabilityConfig::gaussian_sigma is measured in.
enum class SigmaUnit {
  px,             // pixels
  mm,             // millimetres at the working pitch: sigma_px = sigma / pitch
  contact_width,  // a share of the gripper's contact width along the closing direction
                  // (GripperModel::contact_width_mm: the two-finger opening, the pad diameter):
                  // sigma_px = sigma * contact_width_mm / pitch
};
const char* to_string(SigmaUnit u);

struct GraspabilityConfig {
  int orientations = 8;          // N
  std::string kernel = "auto";   // any registered kernel name; results never depend on it
  int kernel_threads = 1;        // threads inside one kernel call
  int threads = 1;               // candidates evaluated in parallel
  // The Gaussian g of eq. 12, in gaussian_sigma_unit; truncated at 3 sigma. 0 = no smoothing.
  // Default 0.3 contact widths (7.2 mm for the shipped 24 mm opening, 3 mm for the 10 mm pad),
  // chosen by bin-clearing trials against the judge (README "Defaults chosen by measurement"):
  // at 2 px the scores saturate at 1.0 and the tie rule, not the score, places the fingers.
  double gaussian_sigma = 0.3;
  SigmaUnit gaussian_sigma_unit = SigmaUnit::contact_width;
  // What the gripper may not enter: pixels without a measurement, and outside the image.
  bool invalid_is_collision = true;
  bool border_is_collision = true;
  // How high an unmeasured pixel's obstacle reaches (with invalid_is_collision). A run of
  // unmeasured pixels along an image row, ended on both sides by measured pixels and at most
  // max_shadow_mm long at the working pitch, is an obstacle up to the straight line between the
  // heights of those two pixels: that is where a projector shadow's hidden surface lies below
  // (the projector ray grazing the occluder's edge lands on the far end), for a sensor whose
  // baseline runs along the image rows (rectified structured light and stereo); a hole inside a
  // surface lies on it. Longer runs and runs reaching the image's left or right border are
  // obstacles at any height. 0 = every unmeasured pixel an obstacle at any height (the rule
  // before; in a deep pile, where a third of the inside is shadow, no finger fits anywhere).
  double max_shadow_mm = 20.0;
  // The fingers stop this far above the reference plane (the bin floor) even when the gripper's
  // d would take them lower: d_eff = clamp(h - floor_clearance_mm, 0, d). Negative = no clamp.
  double floor_clearance_mm = 2.0;
  // Peaks within this of the maximum score are ties, resolved by distance to the centroid.
  double tie_tolerance = 1e-6;
  // Multi-finger contact rule (eq. 13) as a share: contact_i needs
  // T_i >= max(t_min, ceil(contact_min_share * min(|H_t^i|, A))), t_min being the gripper's
  // contact_min_count and A the candidate segment's area in pixels: a share of the contact region,
  // or of the part's visible face when that is smaller (a nut smaller than the share of the gap
  // would otherwise never be graspable alone). 0 = t_min alone (the paper). In [0, 1]. A vacuum
  // pad ignores it (its share is its contact_ratio). Default 0.2, measured with the sigma above:
  // with t_min alone a corner of the part in the gap counts as contact and the fingers close
  // beside the part.
  double contact_min_share = 0.2;
  // Vacuum: a pad needs a flat face. Candidates whose plane fit is worse than this RMS (mm), or
  // tilted more than max_tilt_deg, are skipped (0 = no limit). auto (the default): per candidate,
  // auto_vacuum_flatness_mm of the noise at its depth (noise.h; 0.5 mm on a noise-free frame).
  AutoMm vacuum_max_plane_rms_mm;
  double vacuum_max_tilt_deg = 50.0;
  // Keep each candidate's "graspable anywhere" map (for the overlay).
  bool keep_maps = true;
  // Keep every intermediate map of every candidate (CandidateGrasp::maps: W_t, W_c, T_i, C_i,
  // the graspable decisions and G_i; the paper's Fig. 7). Off by default: it costs memory and a
  // full count and smoothing per orientation. Results are the same either way.
  bool record_maps = false;
};

// keep_maps and record_maps say what to keep, not how to compute, so they are not recorded.
nlohmann::json to_json(const GraspabilityConfig& c);
void from_json(const nlohmann::json& j, GraspabilityConfig& c, const std::string& source);
// Throws fge::Error naming the flag of the first nonsense value (including an unknown kernel).
void validate(const GraspabilityConfig& c);
// The vacuum flatness limit for one candidate: the configured one, or (auto) derived from the
// noise at the candidate's depth.
double vacuum_flatness_limit_mm(const GraspabilityConfig& config, const Candidate& c);

// The Gaussian's sigma in pixels for this gripper model (its pitch and contact width); throws
// fge::Error("--sigma", ...) when it exceeds 100 px.
double gaussian_sigma_px(const GraspabilityConfig& c, const GripperModel& gripper);
// The contact thresholds used per orientation on a candidate of `candidate_area_px` pixels: the
// model's contact_threshold (t_min or S_t), raised by contact_min_share for a multi-finger
// gripper (a vacuum pad's S_t is left as it is). CandidateSearch::contact_threshold holds them.
std::vector<std::int32_t> contact_thresholds(const GraspabilityConfig& c, const GripperModel& gripper,
                                             int candidate_area_px);

// Where and with which thresholds one candidate is searched -- the one derivation, used by the
// evaluator and by analysis/ (compare_kernels re-counts exactly these windows).
struct CandidateSearch {
  Rect roi;     // positions searched: the candidate's bounds grown by the mask radius, in the image
  Rect window;  // pixels the counts read: roi grown by the mask radius, in the image
  double surface_height_mm = 0.0;      // h: W_t = W >= h (eq. 8)
  double depth_below_surface_mm = 0.0; // d_eff: W_c = W >= h - d_eff (eq. 9)
  bool counts_collision = false;       // C is counted (multi-finger gripper with a collision region)
  int max_shadow_px = 0;               // max_shadow_mm at the model's pitch (threshold_collision)
  std::vector<std::int32_t> contact_threshold;  // t_i per orientation: contact_i = T_i >= t_i
};
// Whether C is counted at all: a multi-finger gripper with a collision region (a vacuum target never is).
bool counts_collision(const GripperModel& gripper);
// d_eff of eq. 9 on candidate `c`: the gripper's d, clamped so the fingers stop
// config.floor_clearance_mm above the reference plane: clamp(h - floor_clearance_mm, 0, d)
// (no clamp when the clearance is negative). The collision counts look down to h - d_eff, and the
// fingertips go there (grasp_depth). The one derivation: the evaluator and the baselines use it.
double depth_below_surface(const Candidate& c, const GripperModel& gripper, const GraspabilityConfig& config);
CandidateSearch candidate_search(const Candidate& c, const GripperModel& gripper, Size image_size,
                                 const GraspabilityConfig& config);
// Why a candidate is not evaluated (a vacuum pad on a face not flat or tilted too far), or "".
std::string skip_reason(const Candidate& c, const GripperModel& gripper, const GraspabilityConfig& config);

// Every intermediate map of one candidate (GraspabilityConfig::record_maps), the paper's Fig. 7.
// Per-orientation maps are roi-sized ((x, y) is image pixel (roi.x + x, roi.y + y)); W_t and
// W_c are window-sized. Counts come from the configured kernel when it computes counts (every
// shipped kernel does), else from `naive`; all kernels give the same integers.
struct CandidateMaps {
  Rect window;                                   // where contact_region / collision_region lie
  Image<std::uint8_t> contact_region;            // W_t (eq. 8), 0/1
  Image<std::uint8_t> collision_region;          // W_c (eq. 9), 0/1; empty when C is not counted
  std::vector<std::int32_t> contact_threshold;   // t_i: contact_i = T_i >= t_i
  std::vector<Image<std::int32_t>> contact_counts;    // T_i (eq. 10)
  std::vector<Image<std::int32_t>> collision_counts;  // C_i (eq. 11); empty when C is not counted
  // contact_i AND NOT collide_i (multi-finger), or full_i (vacuum): the input of eq. 12, 0/1.
  std::vector<Image<std::uint8_t>> graspable;
  std::vector<Image<float>> graspability;        // G_i (eq. 12), the whole roi
};

// The best pose found on one candidate.
struct CandidateGrasp {
  int candidate = 0;
  bool found = false;            // false: no position scored above 0, or the candidate was skipped
  std::string skipped;           // why it was not evaluated (vacuum flatness), empty if it was
  double score = 0.0;            // f at the peak
  int x = 0, y = 0;              // peak pixel
  int orientation = 0;           // i*
  double theta = 0.0;            // theta_i* in radians
  double depth_below_surface_mm = 0.0;  // d_eff used for the collision threshold and the pose
  Rect roi;                      // the searched rectangle
  Image<std::uint8_t> graspable; // roi-sized: 1 where f > 0 for some orientation (if keep_maps)
  std::shared_ptr<const CandidateMaps> maps;  // if record_maps (and the candidate was not skipped)
};

// Thresholded scene regions for one candidate (eq. 8-9), over `window` only; other pixels of
// the buffers are left as they were. An unmeasured pixel collides when invalid_is_collision and
// its row's run of unmeasured pixels is longer than max_shadow_px, reaches the image's left or
// right border, or its straight line between the run's two measured ends is >= h - d at the pixel
// (GraspabilityConfig::max_shadow_mm; max_shadow_px 0 = whenever invalid_is_collision).
void threshold_contact(const HeightMap& map, double h, Rect window, Image<std::uint8_t>& contact);
void threshold_collision(const HeightMap& map, double h_minus_d, bool invalid_is_collision, int max_shadow_px,
                         Rect window, Image<std::uint8_t>& collision);
// max_shadow_mm in pixels at `pitch_mm` (rounded down; 0 when max_shadow_mm is 0).
int max_shadow_px(const GraspabilityConfig& c, double pitch_mm);

// eq. 12 as the pipeline computes it (graspability_stages.h's GaussianSmoother): `binary` (0/1)
// smoothed by a normalised Gaussian truncated at ceil(3 sigma), with zero padding outside it.
void gaussian_smooth(const Image<std::uint8_t>& binary, double sigma_px, Image<float>& out);

// Prepared once per gripper model and image size; evaluates candidates of any number of frames.
class GraspabilityEvaluator {
 public:
  GraspabilityEvaluator(const GripperModel& gripper, Size image_size, const GraspabilityConfig& config);
  ~GraspabilityEvaluator();
  GraspabilityEvaluator(const GraspabilityEvaluator&) = delete;
  GraspabilityEvaluator& operator=(const GraspabilityEvaluator&) = delete;

  // One result per candidate, in candidate order. Deterministic whatever config.threads is; an
  // fge::Error thrown while evaluating any candidate (on any thread) reaches the caller.
  std::vector<CandidateGrasp> evaluate(const HeightMap& map, const Segmentation& segmentation);
  // The same, into `results` (resized to the candidates), reusing its graspable maps' buffers.
  void evaluate(const HeightMap& map, const Segmentation& segmentation, std::vector<CandidateGrasp>& results);

  const GripperModel& gripper() const { return gripper_; }
  double sigma_px() const { return sigma_px_; }

 private:
  struct Worker;
  void evaluate_one(Worker& w, const HeightMap& map, const Segmentation& seg, const Candidate& c,
                    CandidateGrasp& result) const;
  void decide(Worker& w, const HeightMap& map, const CandidateSearch& s) const;
  void search_orientation(Worker& w, const Segmentation& seg, const CandidateSearch& s, int i,
                          std::uint8_t* graspable_map) const;
  void record_maps(Worker& w, const CandidateSearch& s, CandidateGrasp& result) const;

  GripperModel gripper_;
  Size size_;
  GraspabilityConfig config_;
  double sigma_px_ = 0.0;
  stages::GaussianSmoother smoother_{0.0};
  std::vector<std::int32_t> collision_thresholds_;
  std::vector<std::unique_ptr<Worker>> workers_;
};

}  // namespace fge::pipeline
