#include "fge/datasets/physics.h"

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/random.h"
#include "fge/datasets/pile.h"

namespace fge::datasets {
namespace {

Part box_part(double x, double y, double z, std::string material = "") {
  return make_part(PartSpec{.kind = "box", .dimensions = {{"x", x}, {"y", y}, {"z", z}}, .material = std::move(material)});
}

Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(x, y, z);
  return pose;
}

TEST(Material, SteelByDefaultAndDensityGivesTheMass) {
  const Part steel = box_part(20, 12, 8);
  EXPECT_EQ(steel.material.name, "steel");
  EXPECT_EQ(steel.material.density_kg_m3, 7850.0);
  EXPECT_NEAR(mass_kg(steel), 20 * 12 * 8 * 1e-9 * 7850.0, 1e-9);
  const Part alu = box_part(20, 12, 8, "aluminium");
  EXPECT_NEAR(mass_kg(alu) / mass_kg(steel), 2700.0 / 7850.0, 1e-9);
  const Part custom = make_part(PartSpec{.kind = "nut", .density_kg_m3 = 1000.0});
  EXPECT_EQ(custom.material.name, "custom");
  EXPECT_EQ(custom.material.density_kg_m3, 1000.0);
  EXPECT_THROW(make_part(PartSpec{.kind = "nut", .material = "unobtainium"}), Error);
  EXPECT_THROW(make_part(PartSpec{.kind = "nut", .density_kg_m3 = -5}), Error);
  EXPECT_THROW(make_part(PartSpec{.kind = "nut", .material = "custom"}), Error);
  // Recorded with the resolved material, and read back to the same part.
  const PartSpec spec{.kind = "washer", .material = "brass"};
  const PartSpec back = part_spec_from_json(to_json(spec), "spec");
  EXPECT_EQ(make_part(back).material.density_kg_m3, 8500.0);
  EXPECT_EQ(to_json(back), to_json(spec));
}

TEST(PhysicsWorld, MassesComeFromTheMaterial) {
  const std::vector<Part> models = {box_part(20, 12, 8), box_part(20, 12, 8, "abs")};
  PhysicsWorld world(BinConfig{}, PhysicsConfig{}, models);
  EXPECT_NEAR(world.mass_kg(0), mass_kg(models[0]), 1e-12);
  EXPECT_NEAR(world.mass_kg(1), mass_kg(models[1]), 1e-12);
  const int h = world.add_part(1, at(0, 0, 20));
  EXPECT_NEAR(1.0 / world.body(h).getInvMass(), mass_kg(models[1]), 1e-6);
}

// A resting box presses on the floor with its weight: the contact impulses per step, converted
// with kBulletUnitsPerNewton, sum to m g in newtons. This pins masses, gravity and units together.
TEST(PhysicsWorld, RestingBoxWeighsMTimesG) {
  const std::vector<Part> models = {box_part(20, 12, 8)};
  PhysicsConfig physics;
  PhysicsWorld world(BinConfig{}, physics, models);
  const int h = world.add_part(0, at(0, 0, 4.5));
  const auto result = world.settle(2000);
  EXPECT_TRUE(result.settled);
  world.body(h).activate(true);
  world.step();
  double impulse = 0;
  auto& dispatcher = *world.world().getDispatcher();
  for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold* manifold = dispatcher.getManifoldByIndexInternal(m);
    for (int c = 0; c < manifold->getNumContacts(); ++c) impulse += manifold->getContactPoint(c).getAppliedImpulse();
  }
  const double force_n = impulse / physics.time_step_s / kBulletUnitsPerNewton;
  EXPECT_NEAR(force_n, world.mass_kg(0) * 9.81, 0.05 * world.mass_kg(0) * 9.81);
  // At rest on the floor, the right way up: the box's centre is half its height above it.
  EXPECT_NEAR(world.pose(h).translation().z(), 4.0, 0.4);
  EXPECT_LT(world.linear_speed_mm_s(h), physics.settle_linear_mm_s);
}

// At rest means no net motion over a window of settle_steps steps (a part's displacement and
// rotation over the window, divided by its duration, below the settle speeds): a box lying still
// settles in the first window, one sliding on a frictionless floor faster than
// settle_linear_mm_s never does, one sliding slower settles.
TEST(PhysicsWorld, SettleJudgesNetMotionOverAWindow) {
  PhysicsConfig physics;
  physics.friction = 0;
  physics.rolling_friction_mm = 0;
  physics.linear_damping = 0;
  auto sliding = [&](double speed_mm_s, int max_steps) {
    PhysicsWorld world(BinConfig{}, physics, {box_part(20, 12, 8)});
    const int h = world.add_part(0, at(-40, 0, 4));
    world.body(h).setLinearVelocity(btVector3(btScalar(speed_mm_s * kBulletUnitsPerMm), 0, 0));
    return world.settle(max_steps);
  };
  const auto still = sliding(0, 1000);
  EXPECT_TRUE(still.settled);
  EXPECT_EQ(still.steps, physics.settle_steps);
  const auto fast = sliding(3 * physics.settle_linear_mm_s, 10 * physics.settle_steps);
  EXPECT_FALSE(fast.settled);
  EXPECT_EQ(fast.steps, 10 * physics.settle_steps);
  const auto slow = sliding(0.3 * physics.settle_linear_mm_s, 1000);
  EXPECT_TRUE(slow.settled);
  EXPECT_EQ(slow.steps, physics.settle_steps);
}

// A part that left the bin (here dropped outside its walls: there is nothing below) falls for
// ever; once it is below the bin's floor it no longer holds up the settling of those inside.
TEST(PhysicsWorld, SettleDoesNotWaitForAPartThatLeftTheBin) {
  const BinConfig bin;
  PhysicsWorld world(bin, PhysicsConfig{}, {box_part(20, 12, 8)});
  world.add_part(0, at(0, 0, 4));
  const int out = world.add_part(0, at(bin.inner_length_mm / 2 + 40, 0, 10));
  const auto result = world.settle(2000);
  EXPECT_TRUE(result.settled);
  EXPECT_LT(result.steps, 200);
  EXPECT_LT(world.pose(out).translation().z(), -20);
}

TEST(PhysicsWorld, FreeFallFollowsGravityInMm) {
  PhysicsConfig physics;
  physics.linear_damping = 0;
  PhysicsWorld world(BinConfig{}, physics, {box_part(10, 10, 10)});
  const int h = world.add_part(0, at(0, 0, 200));
  const int steps = 96;  // 0.2 s
  world.step(steps);
  // Bullet integrates semi-implicitly (velocity first): after n steps the drop is g dt^2 n (n + 1) / 2.
  const double dt = physics.time_step_s, t = steps * dt;
  EXPECT_NEAR(200.0 - world.pose(h).translation().z(), physics.gravity_mm_s2 * dt * dt * steps * (steps + 1) / 2, 0.05);
  EXPECT_NEAR(world.linear_speed_mm_s(h), physics.gravity_mm_s2 * t, 1e-3 * physics.gravity_mm_s2 * t);
  EXPECT_EQ(world.steps_taken(), steps);
}

TEST(PhysicsWorld, HandlesAddRemoveAndPartOf) {
  PhysicsWorld world(BinConfig{}, PhysicsConfig{}, {box_part(10, 10, 10), make_part(PartSpec{.kind = "nut"})});
  const int a = world.add_part(0, at(-30, 0, 10));
  const int b = world.add_part(1, at(30, 0, 10));
  const int c = world.add_part(1, at(0, 30, 10));
  EXPECT_EQ(a, 0);
  EXPECT_EQ(b, 1);
  EXPECT_EQ(c, 2);
  EXPECT_EQ(world.model_of(b), 1);
  world.remove_part(b);
  EXPECT_FALSE(world.has_part(b));
  EXPECT_EQ(world.parts(), (std::vector<int>{a, c}));
  EXPECT_EQ(world.part_count(), 2);
  EXPECT_THROW(world.remove_part(b), Error);
  EXPECT_THROW(world.pose(7), Error);
  EXPECT_THROW(world.add_part(2, at(0, 0, 10)), Error);
  EXPECT_EQ(world.add_part(0, at(0, -30, 10)), 3);  // handles are never reused
  EXPECT_EQ(world.part_of(world.body(c)), c);
  for (const auto& bin : world.bin_bodies()) EXPECT_EQ(world.part_of(*bin), std::nullopt);
  // A body the judge adds is not a part.
  btSphereShape sphere(1);
  btRigidBody finger(btRigidBody::btRigidBodyConstructionInfo(0, nullptr, &sphere));
  world.world().addRigidBody(&finger);
  EXPECT_EQ(world.part_of(finger), std::nullopt);
  world.step(5);
  world.world().removeRigidBody(&finger);
}

TEST(PhysicsWorld, PoseRoundTripsThroughTheBodyFrame) {
  // An L-bracket's centre of mass is off its bounding-box centre: pose() must still return the
  // pose it was given (part frame), not the body's.
  PhysicsWorld world(BinConfig{}, PhysicsConfig{}, {make_part(PartSpec{.kind = "l_bracket"})});
  Eigen::Isometry3d pose = at(5, -7, 40);
  pose.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const int h = world.add_part(0, pose);
  EXPECT_GT(world.body_in_part(0).translation().norm(), 1.0);
  EXPECT_TRUE(world.pose(h).matrix().isApprox(pose.matrix().cast<float>(), 1e-4f));
}

PileConfig clearing_pile() {
  PileConfig config;
  config.bin.inner_length_mm = 80;
  config.bin.inner_width_mm = 60;
  config.bin.wall_height_mm = 30;
  config.parts = {PartSpec{.kind = "nut"}, PartSpec{.kind = "washer"}, PartSpec{.kind = "bolt"}, PartSpec{.kind = "box"}};
  config.count = 14;
  config.drop_height_mm = 5;
  return config;
}

std::vector<Part> models_of(const PileConfig& config) {
  std::vector<Part> models;
  for (const auto& spec : config.parts) models.push_back(make_part(spec));
  return models;
}

void expect_at_rest_inside(const Pile& pile, const PileConfig& config, const std::vector<Part>& models) {
  EXPECT_TRUE(pile.settled);
  EXPECT_EQ(pile.fell_out, 0);
  for (const auto& part : pile.parts) {
    EXPECT_LT(part.linear_speed_mm_s, config.physics.settle_linear_mm_s);
    EXPECT_LT(part.angular_speed_rad_s, config.physics.settle_angular_rad_s);
    EXPECT_TRUE(part_inside_bin(config.bin, models[part.model], part.pose));
  }
}

// The bin-clearing loop: take parts out (the top one, then one from the bottom of the pile), let
// the rest settle again, and the remaining parts are at rest, inside the bin, in their order.
TEST(ResettlePile, RemainingPartsComeToRestInsideTheBin) {
  const PileConfig config = clearing_pile();
  const auto models = models_of(config);
  Pile pile = pile_parts(config, models, derive_key(21, 0));
  ASSERT_EQ(pile.parts.size(), 14u);
  for (int round = 0; round < 3; ++round) {
    // Alternately the highest and the lowest part: removing a low one makes the pile move.
    int pick = 0;
    for (int i = 1; i < static_cast<int>(pile.parts.size()); ++i) {
      const float zi = pile.parts[i].pose.translation().z(), zp = pile.parts[pick].pose.translation().z();
      if (round % 2 == 0 ? zi > zp : zi < zp) pick = i;
    }
    const Pile before = pile;
    pile = resettle_pile(config.bin, config.physics, models, before.parts, {pick});
    ASSERT_EQ(pile.parts.size(), before.parts.size() - 1);
    for (std::size_t i = 0, j = 0; i < before.parts.size(); ++i) {
      if (static_cast<int>(i) == pick) continue;
      EXPECT_EQ(pile.parts[j].drop_index, before.parts[i].drop_index);
      EXPECT_EQ(pile.parts[j].model, before.parts[i].model);
      ++j;
    }
    expect_at_rest_inside(pile, config, models);
  }
  // Deterministic: the same removal from the same pile gives the same poses bit for bit.
  const Pile a = resettle_pile(config.bin, config.physics, models, pile.parts, {0, 3});
  const Pile b = resettle_pile(config.bin, config.physics, models, pile.parts, {3, 0});
  ASSERT_EQ(a.parts.size(), b.parts.size());
  for (std::size_t i = 0; i < a.parts.size(); ++i)
    EXPECT_EQ(std::memcmp(a.parts[i].pose.data(), b.parts[i].pose.data(), sizeof(float) * 16), 0);
  EXPECT_THROW(resettle_pile(config.bin, config.physics, models, pile.parts, {99}), Error);
}

// Removing a bottom part under others lets those above fall: they move, then rest again.
TEST(ResettlePile, PartsAboveARemovedPartFallIntoItsPlace) {
  const PileConfig config = clearing_pile();
  const std::vector<Part> models = {box_part(20, 12, 8)};
  PhysicsWorld world(config.bin, config.physics, models);
  world.add_part(0, at(0, 0, 4.2));
  world.add_part(0, at(0, 0, 12.4));
  ASSERT_TRUE(world.settle().settled);
  std::vector<PlacedPart> stack;
  for (int h : world.parts()) stack.push_back({.model = 0, .drop_index = h, .pose = world.pose(h)});
  ASSERT_GT(stack[1].pose.translation().z(), 10.0f);
  const Pile after = resettle_pile(config.bin, config.physics, models, stack, {0});
  ASSERT_EQ(after.parts.size(), 1u);
  EXPECT_NEAR(after.parts[0].pose.translation().z(), 4.0f, 0.4f);
  PileConfig one_model = config;
  one_model.parts = {PartSpec{.kind = "box"}};
  expect_at_rest_inside(after, one_model, models);
}

}  // namespace
}  // namespace fge::datasets
