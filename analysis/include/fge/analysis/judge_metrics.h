#pragma once
// The analytic grasp metrics the judge reports beside its physics outcome, after the two
// best-known grasp benchmarks (definitions and sources: analysis/README.md, "Analytic metrics"):
//   GraspNet-1Billion (Fang et al., CVPR 2020; graspnetAPI): two-finger force closure at the
//     friction coefficients 0.2, 0.4, ..., 1.2 (Nguyen's antipodal test on the two contacts of the
//     closing line), a grasp with fewer than 10 surface points between the fingers being empty;
//   SuctionNet-1Billion (Cao et al., RA-L 2021; suction_annotation): the seal score of the cup's
//     contact ring (72 angular bins) and the wrench score (gravity torque about the cup against
//     the torque it resists).
// These are the pure formulas; the judges sample the scene's meshes for their inputs.

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "fge/analysis/judge.h"

namespace fge::analysis {

// GraspNet-1Billion's friction coefficients, ascending.
inline constexpr std::array<double, 6> kForceClosureFrictions = {0.2, 0.4, 0.6, 0.8, 1.0, 1.2};

// The antipodal angle of two contacts (points and outward surface normals): the larger of the two
// angles between a contact's normal line and the line joining the contacts, in degrees, with the
// normals' orientation ignored (dexnet's force_closure with use_abs_value). 90 for coincident points
// or a zero normal.
double antipodal_angle_deg(const Eigen::Vector3d& p1, const Eigen::Vector3d& n1, const Eigen::Vector3d& p2,
                           const Eigen::Vector3d& n2);
// The smallest friction coefficient of kForceClosureFrictions at which two contacts with this
// antipodal angle are in force closure (tan(angle) <= mu), or nullopt.
std::optional<double> force_closure_mu(double antipodal_angle_deg);

// SuctionNet's seal score from the contact ring: the surface height (mm, towards the cup) in each
// of the ring's angular bins at radius `radius_mm` (nullopt = an empty bin, score 0). Score =
// fit * deform: deform = the smallest ratio of an ideal ring segment to the segment with the
// heights; fit = exp(-1e5 * mean squared deviation of the heights from their mean, in m^2).
double seal_score(const std::vector<std::optional<double>>& ring_heights_mm, double radius_mm);

// The bending torque (N m) a suction cup of radius r resists at a vacuum pressure difference:
// the pressure force on the cup's area acting with the radius as lever, dP * pi r^2 * r.
double suction_bending_resistance_n_m(double vacuum_pressure_kpa, double radius_mm);

// SuctionNet's wrench score: 1 - min(1, tau / resistance), tau = the components perpendicular to
// the cup axis of the gravity torque (mass * g at the centre of mass) about the contact point.
double wrench_score(const Eigen::Vector3d& centre_of_mass_mm, double mass_kg, const Eigen::Vector3d& contact_mm,
                    const Eigen::Vector3d& cup_axis, double gravity_m_s2, double resistance_n_m);

// How often the physics outcome (a pick = single or multiple) and the analytic metrics
// (AnalyticScores::analytic_success) agree, over many judged grasps.
struct AgreementCounts {
  long long both_success = 0;   // picked, and the analytic metrics say good
  long long physics_only = 0;   // picked, the analytic metrics say bad
  long long analytic_only = 0;  // not picked, the analytic metrics say good
  long long both_fail = 0;
  void add(const Judgement& judgement);  // AnalyticScores::analytic_success against the outcome
  void add(bool picked, bool analytic_good);
  void merge(const AgreementCounts& other);
  long long total() const { return both_success + physics_only + analytic_only + both_fail; }
  // (both_success + both_fail) / total; nullopt for no grasps.
  std::optional<double> agreement() const;
};

// The agreement tables of a report, per metric, over the judged grasps of one gripper type.
struct AnalyticAgreement {
  // AnalyticScores::analytic_success: for two-finger grasps GraspNet's verdict (no approach
  // collision, not empty, force closure at JudgeOptions::analytic_friction), for vacuum grasps
  // SuctionNet's (seal score > 0 and wrench score > 0).
  AgreementCounts combined;
  AgreementCounts seal;    // the grasps with a seal score: seal score > 0
  AgreementCounts wrench;  // the grasps with a wrench score: wrench score > 0
  void add(const Judgement& judgement);
  void add(bool picked, const AnalyticScores& scores);  // e.g. from a trial's attempt record
  void merge(const AnalyticAgreement& other);
};

}  // namespace fge::analysis
