#include "fge/datasets/physics.h"

#include <algorithm>
#include <cmath>

#include <BulletCollision/CollisionDispatch/btConvexConvexAlgorithm.h>
#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"

namespace fge::datasets {

namespace {

// Bounds of one convex piece of a part's collision shape in the piece's own frame, its collision
// margin included: a box (centre, half extents along the piece's axes) and the sphere around the
// box's centre. The piece's btCollisionShape points to them (user pointer, with kPieceBoundsTag
// in its user index).
constexpr int kPieceBoundsTag = 0x50434542;  // "PCEB"
struct PieceBounds {
  btVector3 centre{0, 0, 0};
  btVector3 half{0, 0, 0};
  btScalar radius = 0;
};

const PieceBounds* bounds_of(const btCollisionShape& shape) {
  if (shape.getUserIndex() != kPieceBoundsTag) return nullptr;
  return static_cast<const PieceBounds*>(shape.getUserPointer());
}

// True if the pieces' bounds (at their world poses) are further apart than `reach`: first their
// spheres, then their boxes by the separating axis test (the 3 + 3 face normals and the 9 edge
// cross products), then the pieces themselves along the line between the boxes' centres (their
// support points, margins included). The test along an edge cross product L compares the
// unnormalised projections with reach, not reach |L| (|L| <= 1): it may miss a separation, never
// invent one.
bool apart(const btConvexShape& piece_a, const PieceBounds& a, const btTransform& pose_a, const btConvexShape& piece_b,
           const PieceBounds& b, const btTransform& pose_b, btScalar reach) {
  const btVector3 ca = pose_a * a.centre, cb = pose_b * b.centre;
  const btVector3 d = cb - ca;
  const btScalar sphere_reach = a.radius + b.radius + reach;
  if (d.length2() > sphere_reach * sphere_reach) return true;
  const btMatrix3x3& A = pose_a.getBasis();
  const btMatrix3x3 R = A.transposeTimes(pose_b.getBasis());  // b's axes in a's frame (columns)
  const btVector3 t = A.transpose() * d;                         // b's centre in a's frame
  btMatrix3x3 absR;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) absR[i][j] = btFabs(R[i][j]) + btScalar(1e-6);
  const btVector3 &ea = a.half, &eb = b.half;
  for (int i = 0; i < 3; ++i)
    if (btFabs(t[i]) > ea[i] + eb.dot(absR[i]) + reach) return true;
  for (int j = 0; j < 3; ++j) {
    const btScalar rb = eb[j], ra = ea[0] * absR[0][j] + ea[1] * absR[1][j] + ea[2] * absR[2][j];
    if (btFabs(t[0] * R[0][j] + t[1] * R[1][j] + t[2] * R[2][j]) > ra + rb + reach) return true;
  }
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      // L = a_i x b_j; in a's frame its components are (a_i x R_col_j).
      const btScalar ra = ea[i1] * absR[i2][j] + ea[i2] * absR[i1][j];
      const btScalar rb = eb[j1] * absR[i][j2] + eb[j2] * absR[i][j1];
      if (btFabs(t[i2] * R[i1][j] - t[i1] * R[i2][j]) > ra + rb + reach) return true;
    }
  }
  if (d.length2() == 0) return false;
  const btVector3 n = d.normalized();
  const btScalar a_max = (pose_a * piece_a.localGetSupportingVertex(pose_a.getBasis().transpose() * n)).dot(n);
  const btScalar b_min = (pose_b * piece_b.localGetSupportingVertex(pose_b.getBasis().transpose() * -n)).dot(n);
  return b_min - a_max > reach;
}

// The collision algorithm for two convex pieces of parts (hull or capsule children of the part
// compounds): Bullet's own algorithm for the pair (convex-convex: GJK, or the capsule-capsule
// distance) behind a test of the pieces' bounds. Compound x compound pairs every piece of one
// part with every piece of the other whose bounding boxes (world-axis aligned) overlap, and most
// of those pairs are apart (an L-bracket's tilted plate has a large box); GJK then adds no point
// and all Bullet's algorithm does is refresh the pair's manifold. Two pieces whose bounds are
// further apart than the manifold's contact breaking threshold cannot have a point within it, so
// for them this pair only refreshes the manifold, as Bullet would: contacts, manifolds and their
// order stay the same, and so does every trajectory. The first call always goes to Bullet (it
// creates the manifold, at the same moment as without the test).
class CulledPiecePair : public btCollisionAlgorithm {
 public:
  CulledPiecePair(const btCollisionAlgorithmConstructionInfo& ci, btCollisionAlgorithm* inner)
      : btCollisionAlgorithm(ci), inner_(inner), convex_(dynamic_cast<btConvexConvexAlgorithm*>(inner)) {}
  ~CulledPiecePair() override {
    inner_->~btCollisionAlgorithm();
    m_dispatcher->freeCollisionAlgorithm(inner_);
  }

  void processCollision(const btCollisionObjectWrapper* a, const btCollisionObjectWrapper* b,
                        const btDispatcherInfo& info, btManifoldResult* result) override {
    const btPersistentManifold* manifold = convex_ ? convex_->getManifold() : nullptr;
    const PieceBounds* ba = bounds_of(*a->getCollisionShape());
    const PieceBounds* bb = bounds_of(*b->getCollisionShape());
    if (manifold && ba && bb) {
      // A thousandth of the reach and of the sizes to spare for rounding.
      const btScalar reach = btScalar(1.001) * (manifold->getContactBreakingThreshold() +
                                               result->m_closestPointDistanceThreshold) +
                             btScalar(1e-3) * (ba->radius + bb->radius);
      if (apart(static_cast<const btConvexShape&>(*a->getCollisionShape()), *ba, a->getWorldTransform(),
                static_cast<const btConvexShape&>(*b->getCollisionShape()), *bb, b->getWorldTransform(), reach)) {
        result->setPersistentManifold(const_cast<btPersistentManifold*>(manifold));
        result->refreshContactPoints();
        return;
      }
    }
    inner_->processCollision(a, b, info, result);
  }
  btScalar calculateTimeOfImpact(btCollisionObject* a, btCollisionObject* b, const btDispatcherInfo& info,
                                 btManifoldResult* result) override {
    return inner_->calculateTimeOfImpact(a, b, info, result);
  }
  void getAllContactManifolds(btManifoldArray& manifolds) override { inner_->getAllContactManifolds(manifolds); }

  struct CreateFunc : btCollisionAlgorithmCreateFunc {
    explicit CreateFunc(btCollisionAlgorithmCreateFunc* bullet) : bullet(bullet) {}
    btCollisionAlgorithm* CreateCollisionAlgorithm(btCollisionAlgorithmConstructionInfo& ci,
                                                   const btCollisionObjectWrapper* a,
                                                   const btCollisionObjectWrapper* b) override {
      btCollisionAlgorithm* inner = bullet->CreateCollisionAlgorithm(ci, a, b);
      void* memory = ci.m_dispatcher1->allocateCollisionAlgorithm(sizeof(CulledPiecePair));
      return new (memory) CulledPiecePair(ci, inner);
    }
    btCollisionAlgorithmCreateFunc* bullet;  // the default configuration's, for the same pair
  };

 private:
  btCollisionAlgorithm* inner_;
  btConvexConvexAlgorithm* convex_;  // inner_ when it is Bullet's convex-convex algorithm
};

}  // namespace

btVector3 to_bullet(const Eigen::Vector3d& mm) {
  return btVector3(btScalar(mm.x() * kBulletUnitsPerMm), btScalar(mm.y() * kBulletUnitsPerMm),
                   btScalar(mm.z() * kBulletUnitsPerMm));
}

btTransform to_bullet(const Eigen::Isometry3d& pose_mm) {
  const Eigen::Matrix3d& R = pose_mm.linear();
  const btMatrix3x3 basis(btScalar(R(0, 0)), btScalar(R(0, 1)), btScalar(R(0, 2)), btScalar(R(1, 0)), btScalar(R(1, 1)),
                          btScalar(R(1, 2)), btScalar(R(2, 0)), btScalar(R(2, 1)), btScalar(R(2, 2)));
  return btTransform(basis, to_bullet(pose_mm.translation()));
}

Eigen::Vector3d from_bullet(const btVector3& p) {
  return Eigen::Vector3d(p.x(), p.y(), p.z()) / kBulletUnitsPerMm;
}

Eigen::Isometry3d from_bullet(const btTransform& t) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) pose.linear()(r, c) = t.getBasis()[r][c];
  pose.translation() = from_bullet(t.getOrigin());
  return pose;
}

// A part model's collision shape, with the rigid-body frame at its centre of mass along its
// principal axes (Bullet assumes both).
struct PhysicsWorld::Model {
  std::vector<std::unique_ptr<btConvexShape>> pieces;
  std::unique_ptr<btCompoundShape> shape;
  btScalar mass = 1;          // kg
  btVector3 inertia{1, 1, 1}; // kg cm^2, principal moments
  double mass_kg = 0;
  Eigen::Isometry3d body_in_part = Eigen::Isometry3d::Identity();
  Eigen::Isometry3f part_in_body = Eigen::Isometry3f::Identity();
  float thinnest_mm = 0;  // smallest extent of a collision piece (for CCD)
  std::vector<PieceBounds> bounds;  // per piece, pointed to by the piece's shape
};

namespace {

// The part's collision shape in its body frame: a hull per convex piece, a capsule per capsule piece.
std::unique_ptr<btCompoundShape> make_compound(const Part& part, const Eigen::Isometry3d& part_to_body, double margin_mm,
                                               std::vector<std::unique_ptr<btConvexShape>>& pieces) {
  auto shape = std::make_unique<btCompoundShape>(true, static_cast<int>(part.convex_pieces.size() + part.capsules.size()));
  for (const auto& piece : part.convex_pieces) {
    auto hull = std::make_unique<btConvexHullShape>();
    for (const auto& p : piece) hull->addPoint(to_bullet(part_to_body * p.cast<double>()), false);
    hull->recalcLocalAabb();
    hull->optimizeConvexHull();
    hull->setMargin(btScalar(margin_mm * kBulletUnitsPerMm));
    shape->addChildShape(btTransform::getIdentity(), hull.get());
    pieces.push_back(std::move(hull));
  }
  for (const auto& c : part.capsules) {
    const Eigen::Vector3d a = part_to_body * c.a.cast<double>(), b = part_to_body * c.b.cast<double>();
    // btCapsuleShapeZ: the segment along the child's z axis, centred on its origin.
    auto capsule = std::make_unique<btCapsuleShapeZ>(btScalar(c.radius * kBulletUnitsPerMm),
                                                     btScalar((b - a).norm() * kBulletUnitsPerMm));
    Eigen::Isometry3d child = Eigen::Isometry3d::Identity();
    child.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), b - a).toRotationMatrix();
    child.translation() = 0.5 * (a + b);
    shape->addChildShape(to_bullet(child), capsule.get());
    pieces.push_back(std::move(capsule));
  }
  return shape;
}

constexpr int kPoolSize = 1024;

}  // namespace

PhysicsWorld::PhysicsWorld(const BinConfig& bin, const PhysicsConfig& physics, const std::vector<Part>& models)
    : bin_(bin), physics_(physics) {
  bin_.validate("bin");
  physics_.validate("physics");
  for (const Part& part : models) {
    auto model = std::make_unique<Model>();
    const auto props = mass_properties(part.mesh);
    if (!(props.volume > 0.0))
      throw Error(part.mesh.name, "part mesh has no positive volume (not closed or inside out)");
    if (part.convex_pieces.empty() && part.capsules.empty())
      throw Error(part.mesh.name, "part has no convex pieces or capsules for its collision shape");
    if (!(part.material.density_kg_m3 > 0)) throw Error(part.mesh.name, "part material has no positive density");
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(props.inertia);
    Eigen::Matrix3d axes = eigen.eigenvectors();
    if (axes.determinant() < 0) axes.col(2) = -axes.col(2);  // keep it a rotation
    model->body_in_part.linear() = axes;
    model->body_in_part.translation() = props.centroid;
    model->part_in_body = model->body_in_part.inverse().cast<float>();
    model->shape = make_compound(part, model->body_in_part.inverse(), physics_.collision_margin_mm, model->pieces);
    const double kg_per_mm3 = part.material.density_kg_m3 * 1e-9;
    model->mass_kg = props.volume * kg_per_mm3;
    model->mass = btScalar(model->mass_kg);
    // Unit-density moments (mm^5) -> kg cm^2.
    const Eigen::Vector3d moments = eigen.eigenvalues() * kg_per_mm3 * kBulletUnitsPerMm * kBulletUnitsPerMm;
    model->inertia = btVector3(btScalar(moments.x()), btScalar(moments.y()), btScalar(moments.z()));
    // The thinnest collision piece (a spring's wire, a strip's thickness) sets the CCD threshold.
    model->thinnest_mm = (mesh_max(part.mesh) - mesh_min(part.mesh)).minCoeff();
    for (const auto& piece : part.convex_pieces) {
      Eigen::Vector3f lo = piece.front(), hi = piece.front();
      for (const auto& p : piece) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      model->thinnest_mm = std::min(model->thinnest_mm, (hi - lo).minCoeff());
    }
    for (const auto& c : part.capsules) model->thinnest_mm = std::min(model->thinnest_mm, 2 * c.radius);
    model->bounds.resize(model->pieces.size());
    for (std::size_t i = 0; i < model->pieces.size(); ++i) {
      btConvexShape& piece = *model->pieces[i];
      PieceBounds& bounds = model->bounds[i];
      if (auto* hull = dynamic_cast<btConvexHullShape*>(&piece)) {
        const btVector3* points = hull->getUnscaledPoints();
        btVector3 lo = points[0], hi = lo;
        for (int k = 0; k < hull->getNumPoints(); ++k) lo.setMin(points[k]), hi.setMax(points[k]);
        const btVector3 margin(hull->getMargin(), hull->getMargin(), hull->getMargin());
        bounds.centre = (lo + hi) / 2;
        bounds.half = (hi - lo) / 2 + margin;
        for (int k = 0; k < hull->getNumPoints(); ++k)
          bounds.radius = std::max(bounds.radius, (points[k] - bounds.centre).length());
        bounds.radius += hull->getMargin();
      } else {  // a capsule along its z axis, the radius its margin
        const auto& capsule = dynamic_cast<const btCapsuleShape&>(piece);
        bounds.half = btVector3(capsule.getRadius(), capsule.getRadius(), capsule.getHalfHeight() + capsule.getRadius());
        bounds.radius = capsule.getHalfHeight() + capsule.getRadius();
      }
      piece.setUserPointer(&bounds);
      piece.setUserIndex(kPieceBoundsTag);
    }
    models_.push_back(std::move(model));
  }

  // Bullet's default pools (4096 manifolds, 4096 algorithms) are ~4 MB, linked through on every
  // construction: ~6 % of a 30-part pile's time (two worlds per pile, with pile_stats). Smaller
  // pools; what does not fit in them is allocated one by one, as Bullet does past any pool size.
  btDefaultCollisionConstructionInfo pools;
  pools.m_defaultMaxPersistentManifoldPoolSize = kPoolSize;
  pools.m_defaultMaxCollisionAlgorithmPoolSize = kPoolSize;
  collision_config_ = std::make_unique<btDefaultCollisionConfiguration>(pools);
  dispatcher_ = std::make_unique<btCollisionDispatcher>(collision_config_.get());
  // Pairs of part pieces get the bounds test ahead of Bullet's algorithm (CulledPiecePair).
  for (const int t0 : {CONVEX_HULL_SHAPE_PROXYTYPE, CAPSULE_SHAPE_PROXYTYPE})
    for (const int t1 : {CONVEX_HULL_SHAPE_PROXYTYPE, CAPSULE_SHAPE_PROXYTYPE}) {
      piece_pair_funcs_.push_back(
          std::make_unique<CulledPiecePair::CreateFunc>(collision_config_->getCollisionAlgorithmCreateFunc(t0, t1)));
      dispatcher_->registerCollisionCreateFunc(t0, t1, piece_pair_funcs_.back().get());
    }
  broadphase_ = std::make_unique<btDbvtBroadphase>();
  solver_ = std::make_unique<btSequentialImpulseConstraintSolver>();
  world_ = std::make_unique<btDiscreteDynamicsWorld>(dispatcher_.get(), broadphase_.get(), solver_.get(),
                                                     collision_config_.get());
  world_->setGravity(btVector3(0, 0, btScalar(-physics_.gravity_mm_s2 * kBulletUnitsPerMm)));
  world_->getSolverInfo().m_numIterations = physics_.solver_iterations;
  world_->getSolverInfo().m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;

  // The bin: static boxes, thickened outwards and downwards so fast parts cannot tunnel through;
  // the inner surfaces stay where the rendered bin has them.
  const double floor = std::max(bin_.floor_thickness_mm, 20.0), wall = std::max(bin_.wall_thickness_mm, 10.0);
  const double L = bin_.inner_length_mm, W = bin_.inner_width_mm, H = bin_.wall_height_mm;
  std::vector<BinBox> boxes = {
      {{0, 0, -floor / 2}, {L / 2 + wall, W / 2 + wall, floor / 2}},
      {{0, -(W + wall) / 2, H / 2}, {L / 2 + wall, wall / 2, H / 2}},
      {{0, (W + wall) / 2, H / 2}, {L / 2 + wall, wall / 2, H / 2}},
      {{-(L + wall) / 2, 0, H / 2}, {wall / 2, W / 2, H / 2}},
      {{(L + wall) / 2, 0, H / 2}, {wall / 2, W / 2, H / 2}},
  };
  const std::vector<BinBox> rendered = bin_boxes(bin_);
  boxes.insert(boxes.end(), rendered.begin() + 5, rendered.end());  // the dividers, as rendered
  // One static body per box: a part then meets only the boxes near it, each as a convex box
  // (a single compound of all boxes paired every part with the whole bin, compound to compound).
  for (const auto& box : boxes) {
    auto shape = std::make_unique<btBoxShape>(to_bullet(box.half_extents));
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, shape.get());
    info.m_startWorldTransform.setIdentity();
    info.m_startWorldTransform.setOrigin(to_bullet(box.centre));
    info.m_friction = btScalar(physics_.friction);
    info.m_restitution = btScalar(physics_.restitution);
    auto body = std::make_unique<btRigidBody>(info);
    body->setUserIndex2(kBinTag);
    body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_HAS_FRICTION_ANCHOR);
    world_->addRigidBody(body.get());
    bin_pieces_.push_back(std::move(shape));
    bin_bodies_.push_back(std::move(body));
  }
}

PhysicsWorld::~PhysicsWorld() {
  // Whatever is still in the world (ours, or bodies and constraints the judge added) leaves it
  // before the world and the shapes go.
  for (int i = world_->getNumConstraints() - 1; i >= 0; --i) world_->removeConstraint(world_->getConstraint(i));
  auto& objects = world_->getCollisionObjectArray();
  for (int i = objects.size() - 1; i >= 0; --i) world_->removeCollisionObject(objects[i]);
}

int PhysicsWorld::add_part(int model_index, const Eigen::Isometry3d& pose_mm) {
  if (model_index < 0 || model_index >= model_count())
    throw Error("physics", "no part model " + std::to_string(model_index) + " (the world has " +
                               std::to_string(model_count()) + ")");
  const Model& model = *models_[model_index];
  btRigidBody::btRigidBodyConstructionInfo info(model.mass, nullptr, model.shape.get(), model.inertia);
  info.m_startWorldTransform = to_bullet(pose_mm * model.body_in_part);
  info.m_friction = btScalar(physics_.friction);
  info.m_restitution = btScalar(physics_.restitution);
  info.m_rollingFriction = btScalar(physics_.rolling_friction_mm * kBulletUnitsPerMm);
  info.m_spinningFriction = btScalar(physics_.rolling_friction_mm * kBulletUnitsPerMm);
  info.m_linearDamping = btScalar(physics_.linear_damping);
  info.m_angularDamping = btScalar(physics_.angular_damping);
  info.m_linearSleepingThreshold = btScalar(0.5 * physics_.settle_linear_mm_s * kBulletUnitsPerMm);
  info.m_angularSleepingThreshold = btScalar(0.5 * physics_.settle_angular_rad_s);
  auto body = std::make_unique<btRigidBody>(info);
  const int handle = static_cast<int>(slots_.size());
  body->setUserIndex(handle);
  body->setUserIndex2(kPartTag);
  body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_HAS_FRICTION_ANCHOR);
  // Continuous collision detection for thin parts moving more than a third of their thickness.
  body->setCcdMotionThreshold(btScalar(model.thinnest_mm / 3 * kBulletUnitsPerMm));
  body->setCcdSweptSphereRadius(btScalar(model.thinnest_mm / 4 * kBulletUnitsPerMm));
  world_->addRigidBody(body.get());
  slots_.push_back({std::move(body), model_index, 0.0, 0.0});
  return handle;
}

const PhysicsWorld::Slot& PhysicsWorld::slot(int handle) const {
  if (handle < 0 || handle >= static_cast<int>(slots_.size()) || !slots_[handle].body)
    throw Error("physics", "no part with handle " + std::to_string(handle) + " in the world");
  return slots_[handle];
}

void PhysicsWorld::remove_part(int handle) {
  slot(handle);
  world_->removeRigidBody(slots_[handle].body.get());
  slots_[handle].body.reset();
}

bool PhysicsWorld::has_part(int handle) const {
  return handle >= 0 && handle < static_cast<int>(slots_.size()) && slots_[handle].body;
}

std::vector<int> PhysicsWorld::parts() const {
  std::vector<int> handles;
  for (int h = 0; h < static_cast<int>(slots_.size()); ++h)
    if (slots_[h].body) handles.push_back(h);
  return handles;
}

int PhysicsWorld::part_count() const {
  return static_cast<int>(std::count_if(slots_.begin(), slots_.end(), [](const Slot& s) { return bool(s.body); }));
}

int PhysicsWorld::model_of(int handle) const { return slot(handle).model; }

Eigen::Isometry3f PhysicsWorld::pose(int handle) const {
  const Slot& s = slot(handle);
  return from_bullet(s.body->getWorldTransform()).cast<float>() * models_[s.model]->part_in_body;
}

double PhysicsWorld::linear_speed_mm_s(int handle) const {
  return slot(handle).body->getLinearVelocity().length() / kBulletUnitsPerMm;
}

double PhysicsWorld::angular_speed_rad_s(int handle) const { return slot(handle).body->getAngularVelocity().length(); }

double PhysicsWorld::net_linear_speed_mm_s(int handle) const { return slot(handle).net_linear_mm_s; }

double PhysicsWorld::net_angular_speed_rad_s(int handle) const { return slot(handle).net_angular_rad_s; }

std::optional<int> PhysicsWorld::part_of(const btCollisionObject& object) const {
  if (object.getUserIndex2() != kPartTag) return std::nullopt;
  const int handle = object.getUserIndex();
  if (!has_part(handle) || slots_[handle].body.get() != &object) return std::nullopt;
  return handle;
}

double PhysicsWorld::mass_kg(int model) const {
  if (model < 0 || model >= model_count()) throw Error("physics", "no part model " + std::to_string(model));
  return models_[model]->mass_kg;
}

Eigen::Isometry3d PhysicsWorld::body_in_part(int model) const {
  if (model < 0 || model >= model_count()) throw Error("physics", "no part model " + std::to_string(model));
  return models_[model]->body_in_part;
}

btRigidBody& PhysicsWorld::body(int handle) { return *slot(handle).body; }
const btRigidBody& PhysicsWorld::body(int handle) const { return *slot(handle).body; }

void PhysicsWorld::step(int steps) {
  for (int i = 0; i < steps; ++i) {
    world_->stepSimulation(btScalar(physics_.time_step_s), 0);
    ++steps_taken_;
  }
}

PhysicsWorld::SettleResult PhysicsWorld::settle(int max_steps) {
  if (max_steps < 0) max_steps = physics_.max_steps;
  SettleResult result;
  // The net motion of every part over a window of settle_steps steps: its displacement and its
  // rotation angle between the window's first and last pose, over the window's duration.
  // A part below the bottom of the floor has left the bin for good (over a wall or through the
  // floor) and no longer counts: waiting for it would only time its fall.
  const btScalar gone_z = btScalar(-std::max(bin_.floor_thickness_mm, 20.0) * kBulletUnitsPerMm);
  auto poses = [&] {
    std::vector<btTransform> out;
    for (const Slot& s : slots_) out.push_back(s.body ? s.body->getWorldTransform() : btTransform::getIdentity());
    return out;
  };
  std::vector<btTransform> start = poses();
  while (result.steps < max_steps) {
    const int n = std::min(physics_.settle_steps, max_steps - result.steps);
    step(n);
    result.steps += n;
    const double window_s = n * physics_.time_step_s;
    std::vector<btTransform> end = poses();
    bool still = n == physics_.settle_steps;
    for (std::size_t i = 0; i < end.size(); ++i) {
      Slot& s = slots_[i];
      if (!s.body) continue;
      s.net_linear_mm_s = (end[i].getOrigin() - start[i].getOrigin()).length() / kBulletUnitsPerMm / window_s;
      s.net_angular_rad_s = end[i].getRotation().angleShortestPath(start[i].getRotation()) / window_s;
      if (end[i].getOrigin().z() < gone_z) continue;
      if (s.net_linear_mm_s > physics_.settle_linear_mm_s || s.net_angular_rad_s > physics_.settle_angular_rad_s)
        still = false;
    }
    if (still) {
      result.settled = true;
      break;
    }
    start = std::move(end);
  }
  return result;
}

void PhysicsConfig::validate(const std::string& source, const std::string& path) const {
  auto check = [&](bool ok, const char* key, const char* what) {
    if (!ok) throw Error(json::describe(source, json::join_path(path, key)), what);
  };
  check(std::isfinite(time_step_s) && time_step_s > 0 && time_step_s <= 0.05, "time_step_s", "must be in (0, 0.05] s");
  check(solver_iterations >= 1 && solver_iterations <= 1000, "solver_iterations", "must be in [1, 1000]");
  check(max_steps > 0, "max_steps", "must be positive");
  check(settle_steps > 0, "settle_steps", "must be positive");
  check(std::isfinite(settle_linear_mm_s) && settle_linear_mm_s > 0, "settle_linear_mm_s", "must be positive");
  check(std::isfinite(settle_angular_rad_s) && settle_angular_rad_s > 0, "settle_angular_rad_s", "must be positive");
  check(std::isfinite(gravity_mm_s2) && gravity_mm_s2 > 0, "gravity_mm_s2", "must be positive");
  check(friction >= 0 && friction <= 10, "friction", "must be in [0, 10]");
  check(rolling_friction_mm >= 0 && rolling_friction_mm <= 10, "rolling_friction_mm", "must be in [0, 10] mm");
  check(restitution >= 0 && restitution <= 1, "restitution", "must be in [0, 1]");
  check(linear_damping >= 0 && linear_damping <= 1, "linear_damping", "must be in [0, 1]");
  check(angular_damping >= 0 && angular_damping <= 1, "angular_damping", "must be in [0, 1]");
  check(collision_margin_mm > 0 && collision_margin_mm <= 5, "collision_margin_mm", "must be in (0, 5] mm");
  check(max_drop_waves >= 1 && max_drop_waves <= 100, "max_drop_waves", "must be in [1, 100]");
}

nlohmann::json to_json(const PhysicsConfig& p) {
  return {{"time_step_s", p.time_step_s},
          {"solver_iterations", p.solver_iterations},
          {"max_steps", p.max_steps},
          {"settle_steps", p.settle_steps},
          {"settle_linear_mm_s", p.settle_linear_mm_s},
          {"settle_angular_rad_s", p.settle_angular_rad_s},
          {"gravity_mm_s2", p.gravity_mm_s2},
          {"friction", p.friction},
          {"rolling_friction_mm", p.rolling_friction_mm},
          {"restitution", p.restitution},
          {"linear_damping", p.linear_damping},
          {"angular_damping", p.angular_damping},
          {"collision_margin_mm", p.collision_margin_mm},
          {"max_drop_waves", p.max_drop_waves}};
}

PhysicsConfig physics_from_json(const nlohmann::json& j, const std::string& source, const std::string& path) {
  PhysicsConfig p;
  json::ObjectReader r(j, source, path);
  r.read("time_step_s", p.time_step_s)
      .read("solver_iterations", p.solver_iterations)
      .read("max_steps", p.max_steps)
      .read("settle_steps", p.settle_steps)
      .read("settle_linear_mm_s", p.settle_linear_mm_s)
      .read("settle_angular_rad_s", p.settle_angular_rad_s)
      .read("gravity_mm_s2", p.gravity_mm_s2)
      .read("friction", p.friction)
      .read("rolling_friction_mm", p.rolling_friction_mm)
      .read("restitution", p.restitution)
      .read("linear_damping", p.linear_damping)
      .read("angular_damping", p.angular_damping)
      .read("collision_margin_mm", p.collision_margin_mm)
      .read("max_drop_waves", p.max_drop_waves)
      .finish();
  p.validate(source, path);
  return p;
}

}  // namespace fge::datasets
