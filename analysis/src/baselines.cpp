// The baselines that show the judge discriminates: `random` and `highest` (trials_planners.h).
// Both run the pipeline's own front end (height map, segmentation into the K highest candidates)
// and its depth rule, so they differ from fge only in where and at which angle they grasp.

#include "baselines.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Eigenvalues>

#include "fge/core/error.h"
#include "fge/core/random.h"
#include "fge/pipeline/height_map.h"
#include "fge/pipeline/pipeline.h"
#include "fge/pipeline/pose.h"
#include "fge/pipeline/segmentation.h"

namespace fge::analysis {

double minor_axis_theta(const Image<std::int32_t>& labels, int label, Rect bounds) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  for (int y = bounds.y; y < bounds.bottom(); ++y)
    for (int x = bounds.x; x < bounds.right(); ++x)
      if (labels(x, y) == label) {
        // Relative to the bounds' corner: small numbers, exact sums.
        const double u = x - bounds.x, v = y - bounds.y;
        n += 1, sx += u, sy += v, sxx += u * u, sxy += u * v, syy += v * v;
      }
  if (n == 0) throw Error("segment " + std::to_string(label), "has no pixels inside its bounds");
  const double mx = sx / n, my = sy / n;
  Eigen::Matrix2d cov;
  cov << sxx / n - mx * mx, sxy / n - mx * my, sxy / n - mx * my, syy / n - my * my;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(cov);
  const Eigen::Vector2d minor = eigen.eigenvectors().col(0);  // the smaller eigenvalue comes first
  // Image direction (dx, dy) has theta = atan2(-dy, dx) (counter-clockwise as displayed).
  double theta = std::atan2(-minor.y(), minor.x());
  theta = std::fmod(theta, std::numbers::pi);
  if (theta < 0) theta += std::numbers::pi;
  if (theta >= std::numbers::pi) theta = 0;  // fmod rounding at the period's end
  return theta;
}

namespace detail {
namespace {

// The pipeline's front end without the graspability stage: height map, pitch, segmentation.
class FrontEnd {
 public:
  FrontEnd(const pipeline::GripperDescription& gripper, const pipeline::PipelineConfig& config)
      : gripper_(gripper), config_(config) {
    pipeline::validate(config_);
    // The symmetry period the pipeline would use (stored by build_gripper_model); the model's
    // pitch does not matter for the period, the collision rule or d.
    model_ = pipeline::build_gripper_model(gripper_, 1.0, 1);
    period_ = model_.description.period_rad;
  }

  void run(const PlannerInput& in) {
    if (!in.depth_mm || in.depth_mm->empty()) throw Error(in.label, "planner got no depth frame");
    pipeline::make_height_map(*in.depth_mm, config_.height_map, map_, height_scratch_);
    const double z_nominal = config_.working_distance_mm > 0 ? config_.working_distance_mm : map_.median_depth_mm;
    pitch_ = z_nominal / in.camera.fx;
    static const Image<std::uint8_t> no_mask;
    pipeline::segment(map_, config_.segmentation, in.workspace ? *in.workspace : no_mask, pitch_, segmentation_,
                      segmentation_scratch_);
  }

  // The pipeline's pose at (x, y, theta) on candidate `c`: its Z_s (pipeline::grasp_depth) and
  // d_eff (pipeline::depth_below_surface), as rank_grasps and the evaluator take them.
  pipeline::Grasp grasp_at(int x, int y, double theta, int c, const PlannerInput& in) const {
    const pipeline::Candidate& cand = segmentation_.candidates.at(c);
    pipeline::Grasp g;
    g.rank = 1;
    g.x = x, g.y = y;
    g.theta = theta;
    g.candidate = c;
    // The baselines have no contact mask at their arbitrary angle: their contact region is the
    // grasp pixel itself (a pixel of the candidate).
    static const kernels::Mask one_pixel(1, 1, 1);
    pipeline::GraspDepth z = pipeline::grasp_depth(*in.depth_mm, map_, cand, model_, one_pixel, x, y);
    g.depth_mm = z.depth_mm;
    g.depth_source = std::move(z.source);
    const double d = pipeline::depth_below_surface(cand, model_, config_.graspability);
    g.depth_below_surface_mm = d;
    g.pose = pipeline::grasp_pose(x, y, theta, g.depth_mm, d, in.camera, {});
    return g;
  }

  const pipeline::Segmentation& segmentation() const { return segmentation_; }
  const pipeline::HeightMap& map() const { return map_; }
  double period() const { return period_; }

 private:
  pipeline::GripperDescription gripper_;
  pipeline::PipelineConfig config_;
  pipeline::GripperModel model_;
  double period_ = std::numbers::pi;
  double pitch_ = 0;
  pipeline::HeightMap map_;
  pipeline::HeightMapScratch height_scratch_;
  pipeline::Segmentation segmentation_;
  pipeline::SegmentationScratch segmentation_scratch_;
};

// A uniformly random pixel of a uniformly random candidate, at a uniformly random orientation.
class RandomPlanner final : public TrialPlanner {
 public:
  RandomPlanner(const pipeline::GripperDescription& gripper, const pipeline::PipelineConfig& config)
      : front_(gripper, config) {}

  PlannerOutput plan(const PlannerInput& in) override {
    front_.run(in);
    const auto& seg = front_.segmentation();
    PlannerOutput out;
    out.candidates = static_cast<int>(seg.candidates.size());
    if (seg.candidates.empty()) {
      out.note = "no candidate segment";
      return out;
    }
    CounterRng rng(in.key);
    const int c = static_cast<int>(rng.below(seg.candidates.size()));
    const pipeline::Candidate& cand = seg.candidates[c];
    // The k-th pixel of the segment in raster order, k uniform.
    const std::uint64_t k = rng.below(static_cast<std::uint64_t>(cand.area_px));
    std::uint64_t seen = 0;
    int px = -1, py = -1;
    for (int y = cand.bounds.y; y < cand.bounds.bottom() && px < 0; ++y)
      for (int x = cand.bounds.x; x < cand.bounds.right(); ++x)
        if (seg.labels(x, y) == cand.label && seen++ == k) {
          px = x, py = y;
          break;
        }
    if (px < 0) throw Error(in.label, "candidate " + std::to_string(c) + " has fewer pixels than its area");
    const double theta = rng.uniform() * front_.period();
    out.grasp = front_.grasp_at(px, py, theta, c, in);
    return out;
  }

 private:
  FrontEnd front_;
};

// The highest point of the candidates; closing along its segment's minor axis.
class HighestPlanner final : public TrialPlanner {
 public:
  HighestPlanner(const pipeline::GripperDescription& gripper, const pipeline::PipelineConfig& config)
      : front_(gripper, config), vacuum_(gripper.target == pipeline::TargetFunction::vacuum) {}

  PlannerOutput plan(const PlannerInput& in) override {
    front_.run(in);
    const auto& seg = front_.segmentation();
    const auto& map = front_.map();
    PlannerOutput out;
    out.candidates = static_cast<int>(seg.candidates.size());
    int best_c = -1, bx = 0, by = 0;
    float best_h = 0;
    // Highest valid pixel of any candidate; ties: the lower candidate id, then raster order.
    for (int c = 0; c < static_cast<int>(seg.candidates.size()); ++c) {
      const pipeline::Candidate& cand = seg.candidates[c];
      for (int y = cand.bounds.y; y < cand.bounds.bottom(); ++y)
        for (int x = cand.bounds.x; x < cand.bounds.right(); ++x)
          if (seg.labels(x, y) == cand.label && map.valid(x, y) && (best_c < 0 || map.height(x, y) > best_h)) {
            best_c = c, bx = x, by = y, best_h = map.height(x, y);
          }
    }
    if (best_c < 0) {
      out.note = "no candidate segment";
      return out;
    }
    const pipeline::Candidate& cand = seg.candidates[best_c];
    const double theta = vacuum_ ? 0.0 : minor_axis_theta(seg.labels, cand.label, cand.bounds);
    out.grasp = front_.grasp_at(bx, by, theta, best_c, in);
    out.grasp->score = best_h;
    return out;
  }

 private:
  FrontEnd front_;
  bool vacuum_;
};

}  // namespace

std::unique_ptr<TrialPlanner> make_random_planner(const pipeline::GripperDescription& gripper,
                                                  const pipeline::PipelineConfig& config) {
  return std::make_unique<RandomPlanner>(gripper, config);
}

std::unique_ptr<TrialPlanner> make_highest_planner(const pipeline::GripperDescription& gripper,
                                                   const pipeline::PipelineConfig& config) {
  return std::make_unique<HighestPlanner>(gripper, config);
}

}  // namespace detail
}  // namespace fge::analysis
