#pragma once
// Per-candidate thresholds (paper eq. 8-9), counts through a kernel (eq. 10-11), graspability
// (eq. 12), the target functions (eq. 13-14) and the peak search with the tie rule
// (ALGORITHM.md sections 3, 5, 6).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "fge/core/image.h"
#include "fge/kernels/kernel.h"
#include "fge/pipeline/gripper.h"
#include "fge/pipeline/height_map.h"
#include "fge/pipeline/segmentation.h"

namespace fge::pipeline {

struct GraspabilityConfig {
  int orientations = 8;          // N
  std::string kernel = "naive";  // any registered kernel name
  int kernel_threads = 1;        // threads inside one kernel call
  int threads = 1;               // candidates evaluated in parallel
  // The Gaussian g of eq. 12, in pixels; truncated at 3 sigma. 0 = no smoothing.
  double gaussian_sigma_px = 2.0;
  // What the gripper may not enter: pixels without a measurement, and outside the image.
  bool invalid_is_collision = true;
  bool border_is_collision = true;
  // The fingers stop this far above the reference plane (the bin floor) even when the gripper's
  // d would take them lower: d_eff = clamp(h - floor_clearance_mm, 0, d). Negative = no clamp.
  double floor_clearance_mm = 2.0;
  // Peaks within this of the maximum score are ties, resolved by distance to the centroid.
  double tie_tolerance = 1e-6;
  // Vacuum: a pad needs a flat face. Candidates whose plane fit is worse than this RMS (mm), or
  // tilted more than max_tilt_deg, are skipped (0 = no limit).
  double vacuum_max_plane_rms_mm = 0.5;
  double vacuum_max_tilt_deg = 50.0;
  // Keep each candidate's "graspable anywhere" map (for the overlay).
  bool keep_maps = true;
};

nlohmann::json to_json(const GraspabilityConfig& c);
void from_json(const nlohmann::json& j, GraspabilityConfig& c, const std::string& source);
// Throws fge::Error naming the flag of the first nonsense value (including an unknown kernel).
void validate(const GraspabilityConfig& c);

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
};

// Thresholded scene regions for one candidate (eq. 8-9), over `window` only; other pixels of
// the buffers are left as they were.
void threshold_contact(const HeightMap& map, double h, Rect window, Image<std::uint8_t>& contact);
void threshold_collision(const HeightMap& map, double h_minus_d, bool invalid_is_collision, Rect window,
                         Image<std::uint8_t>& collision);

// eq. 12 (shared by every kernel, so identical decisions give identical scores bit for bit):
// `binary` (0/1) smoothed by a normalised, truncated Gaussian with zero padding outside it.
void gaussian_smooth(const Image<std::uint8_t>& binary, double sigma_px, Image<float>& out);

// Prepared once per gripper model and image size; evaluates candidates of any number of frames.
class GraspabilityEvaluator {
 public:
  GraspabilityEvaluator(const GripperModel& gripper, Size image_size, const GraspabilityConfig& config);
  ~GraspabilityEvaluator();
  GraspabilityEvaluator(const GraspabilityEvaluator&) = delete;
  GraspabilityEvaluator& operator=(const GraspabilityEvaluator&) = delete;

  // One result per candidate, in candidate order. Deterministic whatever config.threads is.
  std::vector<CandidateGrasp> evaluate(const HeightMap& map, const Segmentation& segmentation);
  // The same, into `results` (resized to the candidates), reusing its graspable maps' buffers.
  void evaluate(const HeightMap& map, const Segmentation& segmentation, std::vector<CandidateGrasp>& results);

  const GripperModel& gripper() const { return gripper_; }

 private:
  struct Worker;
  void evaluate_one(Worker& w, const HeightMap& map, const Segmentation& seg, const Candidate& c,
                    CandidateGrasp& result) const;

  GripperModel gripper_;
  Size size_;
  GraspabilityConfig config_;
  std::vector<float> gaussian_weights_;
  std::vector<float> pattern_sums_;  // horizontal Gaussian sums by tap pattern (empty: too many taps)
  std::vector<std::unique_ptr<Worker>> workers_;
};

}  // namespace fge::pipeline
