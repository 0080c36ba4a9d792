#pragma once
// The one way to build a rigid-body world (Bullet 3): the bin as static boxes, parts as compound
// shapes of their convex pieces with masses from their material, stepped at a fixed time step.
// Piles (pile.h), re-settling a pile after parts are taken out, and the grasp judge (analysis/,
// which adds its gripper bodies and constraints through world()) all use it.
//
// Units. Poses in and out of this class are in mm, in the world frame of bin.h (z up, floor top at
// z = 0). Inside Bullet one length unit is 1 cm (Bullet's tolerances, contact breaking threshold and
// sleeping thresholds suit bodies of about one unit; parts are about 10 mm), mass is in kg and time
// in s, so one force unit is 1 kg cm / s^2 = 0.01 N. Convert with the constants below.
//
// Bodies. A part's rigid body sits at its centre of mass on its principal axes (as Bullet
// requires); pose() returns the part frame (the mesh's frame), body_in_part() relates the two.
// Every part body has CF_HAS_FRICTION_ANCHOR, and the solver uses two friction directions, so a
// squeezed part does not creep. Parts carry their handle in btCollisionObject::getUserIndex() and
// kPartTag in getUserIndex2(); the bin carries kBinTag; the judge's own bodies keep Bullet's -1.
//
// Determinism: one world is single-threaded; the same sequence of calls gives bit-identical poses.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <btBulletDynamicsCommon.h>
#include <nlohmann/json_fwd.hpp>

#include "fge/datasets/bin.h"
#include "fge/datasets/parts.h"

namespace fge::datasets {

// Bullet units per SI / mm unit (see the header comment).
inline constexpr double kBulletUnitsPerMm = 0.1;          // length: cm
inline constexpr double kBulletUnitsPerNewton = 100.0;    // force: kg cm / s^2
inline constexpr double kBulletUnitsPerNewtonMetre = 1e4; // torque: kg cm^2 / s^2

struct PhysicsConfig {
  double time_step_s = 1.0 / 480.0;  // 240 Hz lets thin parts jitter and settle later
  int solver_iterations = 10;        // Bullet's sequential-impulse iterations per step
  int max_steps = 2000;              // per drop wave / per settle call
  int settle_steps = 20;             // the at-rest window (settle()): no net motion for this many steps
  double settle_linear_mm_s = 10.0;  // net speed (displacement over the window / its duration)
  double settle_angular_rad_s = 0.5; // net turning rate (rotation angle over the window / its duration)
  double gravity_mm_s2 = 9810.0;
  double friction = 0.6;
  // Resistance to rolling (Bullet's rolling friction, a lever arm): without it cylinders and
  // tubes roll on the flat floor for many seconds.
  double rolling_friction_mm = 0.5;
  double restitution = 0.05;
  double linear_damping = 0.05;
  double angular_damping = 0.2;
  double collision_margin_mm = 0.2;  // Bullet's contact margin around every convex piece
  int max_drop_waves = 3;            // wave 1 drops all parts; later waves replace those that fell out

  // Throws fge::Error naming `source` (a file, "config", a flag) and the key under `path`.
  void validate(const std::string& source, const std::string& path = "") const;
};

nlohmann::json to_json(const PhysicsConfig& physics);
PhysicsConfig physics_from_json(const nlohmann::json& j, const std::string& source, const std::string& path = "");

// mm / world poses <-> Bullet.
btVector3 to_bullet(const Eigen::Vector3d& point_mm);
btTransform to_bullet(const Eigen::Isometry3d& pose_mm);
Eigen::Vector3d from_bullet(const btVector3& point);  // mm
Eigen::Isometry3d from_bullet(const btTransform& pose);  // mm

class PhysicsWorld {
 public:
  static constexpr int kPartTag = 0x50415254;  // "PART", in getUserIndex2() of part bodies
  static constexpr int kBinTag = 0x42494e;     // "BIN"

  // A world holding the bin, ready for parts of `models` (shapes and masses are built once per
  // model and shared by its bodies). Throws fge::Error for a model without positive volume.
  PhysicsWorld(const BinConfig& bin, const PhysicsConfig& physics, const std::vector<Part>& models);
  ~PhysicsWorld();
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;

  // Adds a part of model `model` at `pose_mm` (part frame -> world), at rest. Returns its handle:
  // 0, 1, 2 ... in the order parts are added, never reused.
  int add_part(int model, const Eigen::Isometry3d& pose_mm);
  void remove_part(int handle);             // throws fge::Error for an unknown or removed handle
  bool has_part(int handle) const;
  std::vector<int> parts() const;           // live handles, in the order they were added
  int part_count() const;

  int model_of(int handle) const;
  Eigen::Isometry3f pose(int handle) const;  // part frame -> world (mm)
  double linear_speed_mm_s(int handle) const;   // instantaneous
  double angular_speed_rad_s(int handle) const;
  // The part's net motion over the last window settle() stepped (displacement, and rotation
  // angle, over the window's duration): the speeds the at-rest rule bounds. 0 for a part added
  // since (parts are added at rest).
  double net_linear_speed_mm_s(int handle) const;
  double net_angular_speed_rad_s(int handle) const;
  // The handle of a part body, nullopt for the bin or any other body.
  std::optional<int> part_of(const btCollisionObject& object) const;

  double mass_kg(int model) const;
  Eigen::Isometry3d body_in_part(int model) const;  // rigid-body frame -> part frame (mm)
  int model_count() const { return static_cast<int>(models_.size()); }

  // Steps the world `steps` times by config().time_step_s (no sub-steps).
  void step(int steps = 1);
  struct SettleResult {
    bool settled = false;  // a window of settle_steps steps without net motion
    int steps = 0;         // steps taken
  };
  // Steps in windows of config().settle_steps steps until one passes without net motion (the
  // at-rest rule): every part's displacement over the window, divided by its duration, is at most
  // settle_linear_mm_s, and its rotation angle over it at most settle_angular_rad_s times the
  // duration. Net motion, not the instantaneous velocity: a part at rest that only jitters in its
  // contacts (thin wire, a washer on its edge) does not hold the pile up, one that slides or rolls
  // does. Parts below the bottom of the floor have left the bin and do not count. Stops after
  // max_steps (default config().max_steps).
  SettleResult settle(int max_steps = -1);
  long long steps_taken() const { return steps_taken_; }

  btDiscreteDynamicsWorld& world() { return *world_; }
  const btDiscreteDynamicsWorld& world() const { return *world_; }
  btRigidBody& body(int handle);
  const btRigidBody& body(int handle) const;
  // The bin's static bodies: the floor first, then the walls and dividers (bin_boxes order).
  const std::vector<std::unique_ptr<btRigidBody>>& bin_bodies() const { return bin_bodies_; }
  const BinConfig& bin() const { return bin_; }
  const PhysicsConfig& config() const { return physics_; }

 private:
  struct Model;
  struct Slot {
    std::unique_ptr<btRigidBody> body;  // null once removed
    int model = 0;
    double net_linear_mm_s = 0;  // over the last settle() window
    double net_angular_rad_s = 0;
  };
  const Slot& slot(int handle) const;

  BinConfig bin_;
  PhysicsConfig physics_;
  std::vector<std::unique_ptr<Model>> models_;
  // Bullet's pieces, declared so that the world goes before what it uses.
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config_;
  std::vector<std::unique_ptr<btCollisionAlgorithmCreateFunc>> piece_pair_funcs_;  // see physics.cpp
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btBroadphaseInterface> broadphase_;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver_;
  std::unique_ptr<btDiscreteDynamicsWorld> world_;
  std::vector<std::unique_ptr<btCollisionShape>> bin_pieces_;
  std::vector<std::unique_ptr<btRigidBody>> bin_bodies_;
  std::vector<Slot> slots_;
  long long steps_taken_ = 0;
};

}  // namespace fge::datasets
