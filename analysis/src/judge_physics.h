#pragma once
// The judge's rigid-body world: datasets' PhysicsWorld (the one Bullet world: bin, parts with
// their convex collision shapes and masses from their material; cm, kg, s inside Bullet) set up
// the way the probe found grasping needs: 1 kHz, 100 solver iterations (the probe had 20:
// too few for 1 g parts, JudgeOptions), two friction
// directions, a friction anchor on every body. The judges add their gripper bodies and
// constraints through it; it removes them before the world goes.
//
// Parts near the grasp are dynamic and start asleep at their pile poses (a touch wakes them);
// parts further away are fixed in place: a lift does not disturb them, and a full bin stays cheap.

#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "fge/analysis/judge.h"
#include "fge/datasets/physics.h"

namespace fge::analysis::detail {

// Collision groups of the hand's bodies (parts and bin keep Bullet's default and static filters):
// fingers and pad touch parts and bin, never each other; the palm touches nothing.
constexpr int kGroupHand = 64;
constexpr int kGroupGhost = 128;
constexpr int kMaskHand = 1 | 2;  // btBroadphaseProxy::DefaultFilter | StaticFilter

class JudgeWorld {
 public:
  // Throws fge::Error for a part model without positive volume.
  JudgeWorld(const GroundTruthScene& scene, const JudgeOptions& options, const Eigen::Vector3d& grasp_point_mm);
  ~JudgeWorld();
  JudgeWorld(const JudgeWorld&) = delete;
  JudgeWorld& operator=(const JudgeWorld&) = delete;

  btDiscreteDynamicsWorld& world() { return physics_.world(); }
  void step() { physics_.step(1); }
  int steps() const { return static_cast<int>(physics_.steps_taken()); }
  double time_s() const { return double(physics_.steps_taken()) * physics_.config().time_step_s; }

  int part_count() const { return static_cast<int>(handles_.size()); }
  bool dynamic(int part) const { return dynamic_.at(part); }
  btRigidBody* body(int part) { return &physics_.body(handles_.at(part)); }
  const btRigidBody* body(int part) const { return &physics_.body(handles_.at(part)); }
  double mass_kg(int part) const { return physics_.mass_kg(physics_.model_of(handles_.at(part))); }
  // Part frame -> world (mm), and the centre of mass in the world (mm).
  Eigen::Isometry3d part_pose(int part) const { return physics_.pose(handles_.at(part)).cast<double>(); }
  Eigen::Vector3d centre_of_mass(int part) const;

  // A body of the hand owned by this world. mass 0 = kinematic (moved by set_kinematic_pose).
  btRigidBody* add_hand_body(std::unique_ptr<btCollisionShape> shape, double mass_kg, const btVector3& inertia,
                             const Eigen::Isometry3d& pose_mm, double friction, int group, int mask);
  void set_kinematic_pose(btRigidBody* body, const Eigen::Isometry3d& pose_mm);
  // A constraint owned by this world (collisions between its two bodies disabled when asked).
  void add_constraint(std::unique_ptr<btTypedConstraint> constraint, bool disable_collisions);
  void remove_constraint(btTypedConstraint* constraint);

  // True when the two bodies have a contact point closer than `distance_mm` (negative = penetrating).
  bool touching(const btRigidBody* a, const btRigidBody* b, double distance_mm = 0.1) const;

 private:
  datasets::PhysicsWorld physics_;
  std::vector<int> handles_;  // part index -> PhysicsWorld handle
  std::vector<bool> dynamic_;
  std::vector<std::unique_ptr<btCollisionShape>> hand_shapes_;
  std::vector<std::unique_ptr<btDefaultMotionState>> motion_states_;
  std::vector<std::unique_ptr<btRigidBody>> hand_bodies_;
  std::vector<std::unique_ptr<btTypedConstraint>> constraints_;
};

}  // namespace fge::analysis::detail
