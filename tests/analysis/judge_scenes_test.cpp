// The judges on hand-built scenes with known answers (issue 7): boxes and bars of steel in the
// default bin, grasps placed by hand in the world frame.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>

#include "fge/analysis/judge.h"
#include "fge/analysis/judge_metrics.h"
#include "fge/core/error.h"
#include "fge/pipeline/grippers/two_finger.h"
#include "fge/pipeline/grippers/vacuum.h"
#include "fge/raycast_sensor/sensor.h"

namespace fge::analysis {
namespace {

struct BoxPart {
  double x, y, z;            // dimensions (mm)
  Eigen::Vector3d centre;    // world (mm)
  double yaw_deg = 0;        // about world z
};

// One model per box, each lying on its pose.
GroundTruthScene scene_of(const std::vector<BoxPart>& boxes) {
  GroundTruthScene s;
  for (const BoxPart& b : boxes) {
    datasets::PartSpec spec{.kind = "box"};
    spec.dimensions = {{"x", b.x}, {"y", b.y}, {"z", b.z}};
    s.models.push_back(datasets::make_part(spec));
    datasets::PlacedPart p;
    p.model = static_cast<int>(s.models.size()) - 1;
    p.pose = Eigen::Isometry3f::Identity();
    p.pose.linear() = Eigen::AngleAxisf(float(b.yaw_deg * std::numbers::pi / 180), Eigen::Vector3f::UnitZ()).toRotationMatrix();
    p.pose.translation() = b.centre.cast<float>();
    s.parts.push_back(p);
  }
  sensor::SensorConfig sensor;
  s.camera = sensor.camera;
  s.camera_pose = sensor.camera_pose;
  return s;
}

// Straight down, closing along `closing` (a horizontal world direction), fingertips at `point`.
GraspToJudge top_down(const Eigen::Vector3d& point, const Eigen::Vector3d& closing, int target_instance = 0) {
  GraspToJudge g;
  const Eigen::Vector3d z(0, 0, -1), x = closing.normalized();
  g.hand_in_world.linear().col(0) = x;
  g.hand_in_world.linear().col(1) = z.cross(x);
  g.hand_in_world.linear().col(2) = z;
  g.hand_in_world.translation() = point;
  g.target_instance = target_instance;
  return g;
}

pipeline::GripperDescription two_finger() {
  return pipeline::two_finger_gripper({.opening_mm = 24, .finger_width_mm = 10, .finger_thickness_mm = 5}, 8,
                                      "test_two_finger");
}

pipeline::GripperDescription vacuum() { return pipeline::vacuum_gripper({.pad_diameter_mm = 10}, "test_vacuum"); }

const Eigen::Vector3d kY(0, 1, 0), kX(1, 0, 0);

TEST(TwoFingerJudge, Clear_grasp_succeeds) {
  const GroundTruthScene s = scene_of({{30, 16, 16, {0, 0, 8}}});
  const Judgement j = judge_grasp(s, two_finger(), top_down({0, 0, 8}, kY));
  EXPECT_EQ(j.outcome, Outcome::single_pick) << j.reason;
  EXPECT_EQ(j.lifted, std::vector<int>{0});
  EXPECT_EQ(j.target, 0);
  // The box came up by the lift height, still between the fingers.
  EXPECT_NEAR(j.parts_after[0].translation().z(), 8 + 100, 3);
  EXPECT_LT(j.hold.twist_deg, 3);
  EXPECT_LT(j.hold.slip_mm, 2);
  // Flat parallel faces: antipodal, in force closure at the smallest friction coefficient.
  ASSERT_TRUE(j.analytic.antipodal_angle_deg);
  EXPECT_LT(*j.analytic.antipodal_angle_deg, 1.0);
  EXPECT_EQ(j.analytic.force_closure_mu, 0.2);
  EXPECT_FALSE(j.analytic.empty_closing_region);
  EXPECT_TRUE(j.analytic.analytic_success);
  EXPECT_GT(j.sim_time_s, 0.3);
}

TEST(TwoFingerJudge, Closing_on_nothing_fails) {
  const GroundTruthScene s = scene_of({{30, 16, 16, {0, 0, 8}}});
  const Judgement j = judge_grasp(s, two_finger(), top_down({50, 30, 8}, kY));
  EXPECT_EQ(j.outcome, Outcome::fail) << j.reason;
  EXPECT_NE(j.reason.find("closed on nothing"), std::string::npos) << j.reason;
  EXPECT_TRUE(j.analytic.empty_closing_region);
  EXPECT_FALSE(j.analytic.force_closure_mu);
  EXPECT_FALSE(j.analytic.analytic_success);
}

TEST(TwoFingerJudge, Finger_through_a_neighbour_is_a_collision) {
  // Finger 2 comes down at world y = 12..17; the neighbour stands at y = 11..21, 10 mm tall.
  const GroundTruthScene s = scene_of({{30, 16, 16, {0, 0, 8}}, {10, 10, 10, {0, 16, 5}}});
  const Judgement j = judge_grasp(s, two_finger(), top_down({0, 0, 8}, kY));
  EXPECT_EQ(j.outcome, Outcome::collision) << j.reason;
  EXPECT_NE(j.reason.find("finger 2 hits part 2"), std::string::npos) << j.reason;
  EXPECT_FALSE(j.analytic.analytic_success);
  ASSERT_EQ(j.parts_after.size(), 2u);  // untouched
  EXPECT_TRUE(j.parts_after[1].isApprox(s.parts[1].pose));
}

TEST(TwoFingerJudge, Fingertips_below_the_floor_collide_with_the_bin) {
  const GroundTruthScene s = scene_of({{30, 16, 16, {0, 0, 8}}});
  const Judgement j = judge_grasp(s, two_finger(), top_down({0, 0, -1}, kY));
  EXPECT_EQ(j.outcome, Outcome::collision) << j.reason;
  EXPECT_NE(j.reason.find("the bin"), std::string::npos) << j.reason;
}

// A light thin part (the strip family: 60 x 6 x 1 mm aluminium, 1 g) between the fingers is held,
// not squeezed through: with 20 solver iterations the 50 g fingers closed through it in all four
// poses ("closed on nothing", both fingers touching it, 0.4 mm apart), the cause of most thin-part
// failures in the trials; 50 iterations still failed the strip on its edge, 100 hold all four.
TEST(TwoFingerJudge, Light_thin_strip_between_the_fingers_is_held) {
  struct Pose {
    const char* what;
    double roll_deg, centre_z, tip_z;
  };
  for (const Pose& pose : {Pose{"on its long edge", 90, 3.0, 1.0}, Pose{"flat, pinched across its width", 0, 0.5, 0.3},
                           Pose{"tilted 25 deg", 25, 1.8, 1.0}, Pose{"tilted 25 deg, low tips", 25, 1.8, 0.3}}) {
    SCOPED_TRACE(pose.what);
    GroundTruthScene s = scene_of({});
    s.models.push_back(datasets::make_part(datasets::PartSpec{.kind = "strip"}));
    ASSERT_LT(datasets::mass_kg(s.models[0]), 0.002);
    datasets::PlacedPart p;
    p.model = 0;
    p.pose = Eigen::Isometry3f::Identity();
    p.pose.linear() =
        Eigen::AngleAxisf(float(pose.roll_deg * std::numbers::pi / 180), Eigen::Vector3f::UnitX()).toRotationMatrix();
    p.pose.translation() = Eigen::Vector3f(0, 0, float(pose.centre_z));
    s.parts.push_back(p);
    const Judgement j = judge_grasp(s, two_finger(), top_down({0, 0, pose.tip_z}, kY, 1));
    EXPECT_EQ(j.outcome, Outcome::single_pick) << j.reason;
  }
}

TEST(TwoFingerJudge, Two_parts_side_by_side_in_the_gap_are_a_multiple_pick) {
  const GroundTruthScene s = scene_of({{30, 8, 16, {0, -4.2, 8}}, {30, 8, 16, {0, 4.2, 8}}});
  const Judgement j = judge_grasp(s, two_finger(), top_down({0, 0, 8}, kY));
  EXPECT_EQ(j.outcome, Outcome::multiple_pick) << j.reason;
  EXPECT_EQ(j.lifted, (std::vector<int>{0, 1}));
}

// A long bar held at its very end twists in the fingers (gravity's torque about the closing axis
// beats the friction torque of the two contact patches); held at its middle it does not.
TEST(TwoFingerJudge, Long_part_held_at_its_end_is_worse_than_at_its_middle) {
  const GroundTruthScene s = scene_of({{140, 16, 16, {0, 0, 8}}});
  const Judgement middle = judge_grasp(s, two_finger(), top_down({0, 0, 8}, kY));
  const Judgement end = judge_grasp(s, two_finger(), top_down({63, 0, 8}, kY));
  EXPECT_EQ(middle.outcome, Outcome::single_pick) << middle.reason;
  EXPECT_LT(middle.hold.twist_deg, 3);
  EXPECT_GT(end.hold.twist_deg, middle.hold.twist_deg + 15) << end.reason;
}

// The force model: a box held by friction alone stays up when mu * 2 F >= m (g + a), a = the
// lift's acceleration. Bisect the grip force at which the judge's box stops slipping (held, with
// less than 1 mm of slip in the fingers) and compare it with that prediction, for a gentle lift
// and the default one. Measured (datasets' PhysicsWorld, 1 kHz): 0.95 and 0.90 of the
// prediction (Bullet holds a little more than mu N per contact).
class HoldSlip : public ::testing::TestWithParam<double> {};

TEST_P(HoldSlip, Threshold_matches_the_predicted_grip_force) {
  const GroundTruthScene s = scene_of({{30, 16, 16, {0, 0, 8}}});
  const double mass = datasets::mass_kg(s.models[0]);
  JudgeOptions o;
  o.lift_acceleration_mm_s2 = GetParam();
  const double mu = s.physics.friction * o.finger_friction;
  const double predicted = mass * (s.physics.gravity_mm_s2 + o.lift_acceleration_mm_s2) * 1e-3 / (2 * mu);
  auto holds = [&](double ratio) {
    o.grip_force_n = ratio * predicted;
    const Judgement j = judge_grasp(s, two_finger(), top_down({0, 0, 8}, kY), o);
    return j.outcome == Outcome::single_pick && j.hold.slip_mm < 1.0;
  };
  double lo = 0.5, hi = 2.0;  // slips at lo, holds at hi
  ASSERT_FALSE(holds(lo));
  ASSERT_TRUE(holds(hi));
  for (int i = 0; i < 7; ++i) {
    const double mid = 0.5 * (lo + hi);
    (holds(mid) ? hi : lo) = mid;
  }
  const double measured = 0.5 * (lo + hi);
  std::printf("hold/slip threshold: %.3f x the predicted grip force %.4f N (m = %.1f g, mu = %.2f, a = %.0f mm/s^2)\n",
              measured, predicted, mass * 1e3, mu, o.lift_acceleration_mm_s2);
  RecordProperty("threshold_ratio", std::to_string(measured));
  EXPECT_NEAR(measured, 1.0, 0.15);
}

INSTANTIATE_TEST_SUITE_P(LiftAcceleration, HoldSlip, ::testing::Values(500.0, 3000.0),
                         [](const ::testing::TestParamInfo<double>& info) {
                           return "a" + std::to_string(static_cast<int>(info.param)) + "mm_s2";
                         });

TEST(VacuumJudge, Pad_on_a_flat_face_holds) {
  const GroundTruthScene s = scene_of({{30, 16, 16, {0, 0, 8}}});
  const Judgement j = judge_grasp(s, vacuum(), top_down({0, 0, 16}, kX));
  EXPECT_EQ(j.outcome, Outcome::single_pick) << j.reason;
  EXPECT_EQ(j.lifted, std::vector<int>{0});
  ASSERT_TRUE(j.analytic.seal_score);
  EXPECT_GT(*j.analytic.seal_score, 0.99);
  ASSERT_TRUE(j.analytic.wrench_score);
  EXPECT_GT(*j.analytic.wrench_score, 0.99);
  EXPECT_TRUE(j.analytic.analytic_success);
  EXPECT_FALSE(j.analytic.force_closure_mu);
}

TEST(VacuumJudge, Pad_over_an_edge_does_not_seal) {
  const GroundTruthScene s = scene_of({{30, 16, 16, {0, 0, 8}}});
  const Judgement j = judge_grasp(s, vacuum(), top_down({15, 0, 16}, kX));
  EXPECT_EQ(j.outcome, Outcome::fail) << j.reason;
  EXPECT_NE(j.reason.find("edge"), std::string::npos) << j.reason;
  ASSERT_TRUE(j.analytic.seal_score);
  EXPECT_EQ(*j.analytic.seal_score, 0.0);
  EXPECT_FALSE(j.analytic.analytic_success);
}

TEST(VacuumJudge, Pad_across_two_parts_does_not_seal) {
  const GroundTruthScene s = scene_of({{30, 8, 16, {0, -4.05, 8}}, {30, 8, 16, {0, 4.05, 8}}});
  const Judgement j = judge_grasp(s, vacuum(), top_down({0, 0, 16}, kX));
  EXPECT_EQ(j.outcome, Outcome::fail) << j.reason;
}

// The paper's failure analysis: a heavy part picked far from its centre of mass peels off the pad.
TEST(VacuumJudge, Pad_far_from_the_centre_of_mass_of_a_heavy_part_peels_off) {
  const GroundTruthScene s = scene_of({{140, 20, 10, {0, 0, 5}}});  // steel, 220 g
  const Judgement centre = judge_grasp(s, vacuum(), top_down({0, 0, 10}, kX));
  const Judgement end = judge_grasp(s, vacuum(), top_down({62, 0, 10}, kX));
  EXPECT_EQ(centre.outcome, Outcome::single_pick) << centre.reason;
  EXPECT_EQ(end.outcome, Outcome::fail) << end.reason;
  EXPECT_NE(end.reason.find("peeled off"), std::string::npos) << end.reason;
  EXPECT_GT(*centre.analytic.wrench_score, 0.99);
  EXPECT_EQ(*end.analytic.wrench_score, 0.0);
  EXPECT_GT(*end.analytic.seal_score, 0.99);  // the seal itself is fine
}

// Same scene, grasp and options: the same Judgement, bit for bit.
TEST(Judge, Deterministic) {
  const GroundTruthScene s = scene_of({{30, 16, 16, {0, 0, 8}}, {20, 12, 8, {-25, 10, 4}, 30}});
  for (const auto& [gripper, grasp] :
       {std::pair{two_finger(), top_down({0, 0, 8}, kY)}, std::pair{vacuum(), top_down({0, 0, 16}, kX)}}) {
    const Judgement a = judge_grasp(s, gripper, grasp), b = judge_grasp(s, gripper, grasp);
    EXPECT_EQ(a.outcome, b.outcome);
    EXPECT_EQ(a.reason, b.reason);
    EXPECT_EQ(a.lifted, b.lifted);
    ASSERT_EQ(a.parts_after.size(), b.parts_after.size());
    for (std::size_t i = 0; i < a.parts_after.size(); ++i)
      EXPECT_EQ(std::memcmp(a.parts_after[i].data(), b.parts_after[i].data(), sizeof(float) * 16), 0);
    EXPECT_EQ(std::memcmp(&a.hold, &b.hold, sizeof a.hold), 0);
    EXPECT_EQ(a.steps, b.steps);
    EXPECT_EQ(a.analytic.seal_score, b.analytic.seal_score);
    EXPECT_EQ(a.analytic.antipodal_angle_deg, b.analytic.antipodal_angle_deg);
  }
}

TEST(Judge, Takes_capsule_parts_and_float_poses_as_piles_hold_them) {
  // A coil spring's collision shape is capsules only (no convex pieces); it was refused.
  GroundTruthScene s = scene_of({});
  datasets::PartSpec spec{.kind = "spring"};
  s.models.push_back(datasets::make_part(spec));
  ASSERT_TRUE(s.models[0].convex_pieces.empty());
  ASSERT_FALSE(s.models[0].capsules.empty());
  datasets::PlacedPart p;
  p.pose = Eigen::Isometry3f::Identity();
  // A float rotation composed of many small turns, as a pile's poses are (here 500 turns of
  // 1/500 of a full turn: upright again): it drifts off orthonormal by more than 1e-6 (what a
  // double pose is held to), yet it is a rigid pose.
  Eigen::Matrix3f r = Eigen::Matrix3f::Identity();
  const Eigen::Matrix3f turn =
      Eigen::AngleAxisf(float(2 * std::numbers::pi / 500), Eigen::Vector3f(0.3f, -0.5f, 0.81f).normalized()).toRotationMatrix();
  for (int i = 0; i < 500; ++i) r = turn * r;
  const double drift = (r.cast<double>() * r.cast<double>().transpose() - Eigen::Matrix3d::Identity()).norm();
  ASSERT_GT(drift, 1e-6);
  ASSERT_LT(drift, 1e-4);
  p.pose.linear() = r;
  p.pose.translation() = Eigen::Vector3f(0, 0, 8);  // standing on the floor: 15 mm of coil, 1 mm wire
  s.parts.push_back(p);
  const GraspToJudge across = top_down({0, 0, 8}, kY);
  const Judgement j = judge_grasp(s, two_finger(), across);
  EXPECT_GT(j.steps, 0) << j.reason;  // it reached physics
  EXPECT_EQ(j.target, 0) << j.reason;
  // A scaled pose is still refused.
  s.parts[0].pose.linear() *= 1.001f;
  EXPECT_THROW(judge_grasp(s, two_finger(), across), Error);
}

TEST(Judge, Bad_input_is_a_clear_error) {
  const GroundTruthScene s = scene_of({{30, 16, 16, {0, 0, 8}}});
  const GraspToJudge ok = top_down({0, 0, 8}, kY);
  auto error_of = [](auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  pipeline::GripperDescription three = two_finger();
  three.type = "three_finger_closing";
  EXPECT_NE(error_of([&] { judge_grasp(s, three, ok); }).find("no judge"), std::string::npos);
  GraspToJudge nan = ok;
  nan.hand_in_world.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([&] { judge_grasp(s, two_finger(), nan); }).find("hand pose"), std::string::npos);
  GraspToJudge skewed = ok;
  skewed.hand_in_world.linear() *= 1.5;
  EXPECT_NE(error_of([&] { judge_grasp(s, vacuum(), skewed); }).find("hand pose"), std::string::npos);
  GroundTruthScene empty = s;
  empty.parts.clear();
  EXPECT_NE(error_of([&] { judge_grasp(empty, two_finger(), ok); }).find("no parts"), std::string::npos);
  GraspToJudge wrong_target = ok;
  wrong_target.target_instance = 2;
  EXPECT_NE(error_of([&] { judge_grasp(s, two_finger(), wrong_target); }).find("target instance"), std::string::npos);
  EXPECT_NE(error_of([&] { find_judge("two_finger").judge(s, vacuum(), ok); }).find("not two_finger"), std::string::npos);
  pipeline::GripperDescription no_gap = two_finger();
  no_gap.set_parameters(pipeline::TwoFingerDimensions{.opening_mm = 0, .finger_width_mm = 10, .finger_thickness_mm = 5});
  EXPECT_NE(error_of([&] { judge_grasp(s, no_gap, ok); }).find("opening_mm"), std::string::npos);
  pipeline::GripperDescription no_pad = vacuum();
  no_pad.set_parameters(pipeline::VacuumDimensions{.pad_diameter_mm = std::numeric_limits<double>::quiet_NaN()});
  EXPECT_NE(error_of([&] { judge_grasp(s, no_pad, ok); }).find("pad_diameter_mm"), std::string::npos);
  JudgeOptions bad;
  bad.lift_height_mm = -1;
  EXPECT_NE(error_of([&] { judge_grasp(s, two_finger(), ok, bad); }).find("lift_height_mm"), std::string::npos);
}

}  // namespace
}  // namespace fge::analysis
