#include "fge/datasets/pile.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/random.h"
#include "support/error_of.h"

namespace fge::datasets {
namespace {

PileConfig small_pile(int count) {
  PileConfig config;
  config.bin.inner_length_mm = 80;
  config.bin.inner_width_mm = 60;
  config.bin.wall_height_mm = 30;
  config.parts = {PartSpec{.kind = "nut"}, PartSpec{.kind = "washer"}, PartSpec{.kind = "bolt"}};
  config.count = count;
  config.drop_height_mm = 5;
  config.physics.max_steps = 600;
  return config;
}

std::vector<Part> models_of(const PileConfig& config) {
  std::vector<Part> models;
  for (const auto& spec : config.parts) models.push_back(make_part(spec));
  return models;
}

bool bitwise_equal(const Pile& a, const Pile& b) {
  if (a.parts.size() != b.parts.size()) return false;
  for (std::size_t i = 0; i < a.parts.size(); ++i) {
    if (a.parts[i].model != b.parts[i].model) return false;
    if (std::memcmp(a.parts[i].pose.matrix().data(), b.parts[i].pose.matrix().data(), sizeof(float) * 16) != 0)
      return false;
  }
  return a.steps == b.steps;
}

TEST(Pile, SettlesInsideTheBinAndAtRest) {
  const PileConfig config = small_pile(8);
  const auto models = models_of(config);
  const Pile pile = pile_parts(config, models, derive_key(1, 0));
  EXPECT_TRUE(pile.settled);
  EXPECT_EQ(pile.parts.size(), 8u) << "fell out: " << pile.fell_out;
  for (const auto& part : pile.parts) {
    EXPECT_LT(part.linear_speed_mm_s, config.physics.settle_linear_mm_s);
    EXPECT_LT(part.angular_speed_rad_s, config.physics.settle_angular_rad_s);
    float lowest = 1e9f;
    for (const auto& v : models[part.model].mesh.vertices) {
      const Eigen::Vector3f w = part.pose * v;
      lowest = std::min(lowest, w.z());
      EXPECT_LE(std::abs(w.x()), config.bin.inner_length_mm / 2 + 0.5);
      EXPECT_LE(std::abs(w.y()), config.bin.inner_width_mm / 2 + 0.5);
    }
    EXPECT_GT(lowest, -0.5f) << "part sank into the floor";
    EXPECT_LT(lowest, 3 * 10.0f) << "part floats";
    EXPECT_TRUE(part.pose.linear().isUnitary(1e-4f));
  }
}

TEST(Pile, SameSeedSamePosesBitForBitWhateverThread) {
  const PileConfig config = small_pile(5);
  const auto models = models_of(config);
  const Pile a = pile_parts(config, models, derive_key(42, 3));
  const Pile b = pile_parts(config, models, derive_key(42, 3));
  Pile c;
  std::thread worker([&] { c = pile_parts(config, models, derive_key(42, 3)); });
  worker.join();
  EXPECT_TRUE(bitwise_equal(a, b));
  EXPECT_TRUE(bitwise_equal(a, c));
  const Pile d = pile_parts(config, models, derive_key(42, 4));
  EXPECT_FALSE(bitwise_equal(a, d));
}

TEST(Pile, PartsThatFallOutAreReplaced) {
  // Walls 2 mm high and a 40 mm drop: parts bounce over them, and later waves replace them. Which
  // piles lose a part follows each one's trajectory (a clang build's differs from gcc's), so the
  // invariants hold for every pile of several seeds, and at least one of them must lose a part.
  PileConfig config = small_pile(6);
  config.bin.wall_height_mm = 2;
  config.drop_height_mm = 40;
  config.physics.max_drop_waves = 6;
  const auto models = models_of(config);
  int piles_with_a_fall = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const Pile pile = pile_parts(config, models, derive_key(9, seed));
    piles_with_a_fall += pile.fell_out > 0;
    EXPECT_EQ(pile.dropped, static_cast<int>(pile.parts.size()) + pile.fell_out) << "seed " << seed;
    EXPECT_EQ(static_cast<int>(pile.parts.size()), config.count) << "seed " << seed << ": the count was not made up";
    for (const auto& part : pile.parts)
      EXPECT_TRUE(part_inside_bin(config.bin, models[part.model], part.pose)) << "seed " << seed;
  }
  EXPECT_GT(piles_with_a_fall, 0) << "nothing fell out of any pile: the test no longer tests replacement";
}

TEST(Pile, SceneHasBinThenPartsWithInstanceIds) {
  const PileConfig config = small_pile(3);
  const auto models = models_of(config);
  const Pile pile = pile_parts(config, models, derive_key(5, 0));
  const auto scene = make_scene(config.bin, models, pile);
  ASSERT_EQ(scene.meshes.size(), models.size() + 1);
  ASSERT_EQ(scene.instances.size(), pile.parts.size() + 1);
  EXPECT_EQ(scene.instances[0].instance_id, kBinInstanceId);
  for (std::size_t i = 1; i < scene.instances.size(); ++i) {
    EXPECT_EQ(scene.instances[i].instance_id, static_cast<int>(i));
    EXPECT_EQ(scene.instances[i].mesh, pile.parts[i - 1].model + 1);
  }
}

TEST(Pile, ConfigFromJsonValidates) {
  const auto ok = pile_from_json(nlohmann::json::parse(R"({"count": 4, "parts": ["nut", {"kind": "washer", "weight": 2}],
      "bin": {"inner_length_mm": 100}, "physics": {"max_steps": 50}})"), "config");
  EXPECT_EQ(ok.count, 4);
  EXPECT_EQ(ok.parts.size(), 2u);
  EXPECT_EQ(ok.parts[1].weight, 2.0);
  EXPECT_EQ(ok.bin.inner_length_mm, 100.0);
  // A "bin" object changes only the keys it names: the rest are the default parts box's.
  EXPECT_EQ(ok.bin.inner_width_mm, kPartsBox.inner_width_mm);
  EXPECT_EQ(ok.bin.wall_height_mm, kPartsBox.wall_height_mm);
  EXPECT_EQ(PileConfig{}.bin.inner_length_mm, kPartsBox.inner_length_mm);
  EXPECT_EQ(pile_from_json(nlohmann::json::object(), "config").bin.inner_width_mm, kPartsBox.inner_width_mm);
  EXPECT_EQ(ok.physics.max_steps, 50);
  const auto round_trip = pile_from_json(to_json(ok), "again");
  EXPECT_EQ(to_json(round_trip), to_json(ok));
  auto error_of = [](const char* text) {
    return fge::test_support::error_of([&] { pile_from_json(nlohmann::json::parse(text), "config"); });
  };
  EXPECT_NE(error_of(R"({"count": 0})").find("config: count"), std::string::npos);
  EXPECT_NE(error_of(R"({"cuont": 3})").find("config: cuont"), std::string::npos);
  EXPECT_NE(error_of(R"({"parts": []})").find("config: parts"), std::string::npos);
  EXPECT_NE(error_of(R"({"physics": {"time_step_s": -1}})").find("time_step_s"), std::string::npos);
  EXPECT_NE(error_of(R"({"bin": {"wall_height_mm": "high"}})").find("wall_height_mm"), std::string::npos);
  EXPECT_NE(error_of(R"({"parts": ["gear"]})").find("gear"), std::string::npos);
}

// The deepest overlap between the collision shapes of two parts of the pile (mm, positive = the
// shapes interpenetrate), from Bullet's narrow phase on a fresh world holding the parts at rest.
double deepest_part_overlap_mm(const PileConfig& config, const std::vector<Part>& models, const Pile& pile) {
  PhysicsWorld world(config.bin, config.physics, models);
  for (const auto& p : pile.parts) world.add_part(p.model, p.pose.cast<double>());
  world.world().performDiscreteCollisionDetection();
  double deepest = 0;
  btDispatcher& dispatcher = *world.world().getDispatcher();
  for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold& manifold = *dispatcher.getManifoldByIndexInternal(m);
    if (!world.part_of(*manifold.getBody0()) || !world.part_of(*manifold.getBody1())) continue;
    for (int c = 0; c < manifold.getNumContacts(); ++c)
      deepest = std::max(deepest, -double(manifold.getContactPoint(c).getDistance()) / kBulletUnitsPerMm);
  }
  return deepest;
}

// Each of the Fig. 9 families (spring, hook, strip, slug), alone and all mixed, piles into a
// small bin without blowing up: every part at rest, inside the bin and above the floor, and no two
// parts' collision shapes overlapping by more than 0.5 mm (the contact margin is 0.2 mm).
TEST(Pile, NewFamiliesPileWithoutBlowingUp) {
  const std::vector<std::vector<std::string>> mixes = {{"spring"}, {"hook"}, {"strip"}, {"slug"}, {"spring", "hook", "strip", "slug"}};
  for (const auto& mix : mixes) {
    PileConfig config = small_pile(12);
    config.bin.inner_length_mm = 90;
    config.bin.inner_width_mm = 70;
    config.physics.max_steps = 2000;
    config.parts.clear();
    for (const auto& kind : mix) config.parts.push_back(PartSpec{.kind = kind});
    const std::string label = mix.size() == 1 ? mix[0] : "mixed";
    const auto models = models_of(config);
    const Pile pile = pile_parts(config, models, derive_key(11, mix.size()));
    EXPECT_TRUE(pile.settled) << label;
    EXPECT_EQ(pile.parts.size(), 12u) << label << ": fell out " << pile.fell_out;
    for (const auto& part : pile.parts) {
      EXPECT_TRUE(part_inside_bin(config.bin, models[part.model], part.pose)) << label;
      EXPECT_TRUE(part.pose.linear().isUnitary(1e-4f)) << label;
    }
    EXPECT_LT(deepest_part_overlap_mm(config, models, pile), 0.5) << label;
    // At rest: the pile put into a fresh world and simulated again stays where it is (a thin
    // strip or wire may still jitter in its contacts, so its instantaneous speed is not the test).
    const Pile again = resettle_pile(config.bin, config.physics, models, pile.parts, {});
    EXPECT_TRUE(again.settled) << label;
    ASSERT_EQ(again.parts.size(), pile.parts.size()) << label;
    for (std::size_t i = 0; i < pile.parts.size(); ++i) {
      EXPECT_LT((again.parts[i].pose.translation() - pile.parts[i].pose.translation()).norm(), 1.0f) << label << " " << i;
      EXPECT_LT(Eigen::AngleAxisf(again.parts[i].pose.linear().transpose() * pile.parts[i].pose.linear()).angle(), 0.1f)
          << label << " " << i;
    }
  }
}

// A bin split into two compartments along x: a pile into compartment 1 stays in it, and a
// compartment the bin does not have is an error naming the key.
TEST(Pile, CompartmentPileStaysInItsCompartment) {
  PileConfig config = small_pile(6);
  config.bin.inner_length_mm = 123;
  config.bin.compartments_x = 2;
  config.compartment = 1;
  const BinRegion region = bin_region(config.bin, 1);
  EXPECT_DOUBLE_EQ(region.x0, -61.5 + 60 + 3);
  EXPECT_DOUBLE_EQ(region.x1, 61.5);
  const auto models = models_of(config);
  const Pile pile = pile_parts(config, models, derive_key(4, 2));
  EXPECT_EQ(pile.parts.size(), 6u) << "fell out: " << pile.fell_out;
  for (const auto& part : pile.parts) EXPECT_TRUE(part_inside_bin(config.bin, models[part.model], part.pose, 1));
  config.compartment = 2;
  try {
    config.validate("pile.json");
    ADD_FAILURE() << "compartment 2 of 2 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("compartment"), std::string::npos) << e.what();
  }
}

// Two boxes stacked at the bin's centre and one beside them: two layers at the centre, and one of
// three parts rests on another.
TEST(PileStats, CountsLayersAndPartsRestingOnParts) {
  PileConfig config = small_pile(3);
  config.parts = {PartSpec{.kind = "box"}};  // 20 x 12 x 8 mm, origin at its centre
  const auto models = models_of(config);
  std::vector<PlacedPart> parts(3);
  parts[0].pose.translation() = Eigen::Vector3f(0, 0, 4.0f);
  parts[1].pose.translation() = Eigen::Vector3f(1, 0, 12.1f);
  parts[2].pose.translation() = Eigen::Vector3f(-25, 0, 4.0f);
  const PileStats stats = pile_stats(config.bin, config.physics, models, parts);
  EXPECT_EQ(stats.parts, 3);
  EXPECT_DOUBLE_EQ(stats.layers_at_centre, 2.0);
  EXPECT_DOUBLE_EQ(stats.resting_on_parts, 1.0 / 3.0);
  parts[1].pose.translation() = Eigen::Vector3f(25, 0, 4.0f);  // all on the floor
  const PileStats flat = pile_stats(config.bin, config.physics, models, parts);
  EXPECT_DOUBLE_EQ(flat.layers_at_centre, 1.0);
  EXPECT_DOUBLE_EQ(flat.resting_on_parts, 0.0);
}

TEST(Pile, TooSmallBinIsAnError) {
  PileConfig config = small_pile(2);
  config.bin.inner_length_mm = 8;
  EXPECT_THROW(pile_parts(config, models_of(config), 1), Error);
}

}  // namespace
}  // namespace fge::datasets

namespace fge::datasets {
namespace {

TEST(Pile, RealCadPartsFromStl) {
  const std::string path = std::string(FGE_SHARED_DATA_DIR) + "/cad/o2as/15_SLBNR6.stl";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no shared CAD data";
  PileConfig config = small_pile(4);
  config.parts = {PartSpec{.kind = "stl", .name = "m6_nut", .stl_path = path}};
  const auto models = models_of(config);
  EXPECT_EQ(models[0].mesh.name, "m6_nut");
  const Pile pile = pile_parts(config, models, derive_key(3, 0));
  EXPECT_EQ(pile.parts.size(), 4u);
  for (const auto& part : pile.parts) EXPECT_LT(part.linear_speed_mm_s, config.physics.settle_linear_mm_s);
}

}  // namespace
}  // namespace fge::datasets
