#include "fge/datasets/pile.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/random.h"
#include "fge/core/json.h"
#include "fge/core/stats.h"

namespace fge::datasets {
namespace {

// Stream ids under the scene key: part k of the drop order uses k.

// Where parts are dropped: the region filled, each model's bounding radius about its part frame
// origin, and how many parts a batch drops (about one layer of the region).
struct DropPlan {
  BinRegion region;
  std::vector<float> radius;  // per model
  int batch = 1;
};

DropPlan drop_plan(const BinConfig& bin, int compartment, const std::vector<PartSpec>& mix, const std::vector<Part>& models,
                   int count) {
  DropPlan plan;
  plan.region = bin_region(bin, compartment);
  const double room = std::min(plan.region.length(), plan.region.width());
  double total_weight = 0, mean_area = 0, mean_volume = 0;
  for (std::size_t i = 0; i < models.size(); ++i) {
    const float r = bounding_radius(models[i].mesh);
    if (2.0 * r > room)
      throw Error("bin", "inner size " + std::to_string(plan.region.length()) + " x " + std::to_string(plan.region.width()) +
                             " mm is too small for parts " + std::to_string(2 * r) + " mm across (" + models[i].mesh.name + ")");
    plan.radius.push_back(r);
    const Eigen::Vector3f e = mesh_max(models[i].mesh) - mesh_min(models[i].mesh);
    // Lying on its largest face, a part covers about the two largest extents of its box.
    float a = e.x() * e.y() * e.z() / e.minCoeff();
    total_weight += mix[i].weight;
    mean_area += mix[i].weight * a;
    mean_volume += mix[i].weight * double(e.x()) * e.y() * e.z();
  }
  mean_area /= total_weight;
  mean_volume /= total_weight;
  const double area = plan.region.length() * plan.region.width();
  plan.batch = std::max(1, static_cast<int>(area / mean_area));
  // Even packed like their bounding boxes, this many parts would not fit below the rim.
  if (count * mean_volume > area * bin.wall_height_mm)
    throw Error("count", std::to_string(count) + " parts do not fit into the " + std::to_string(int(plan.region.length())) +
                             " x " + std::to_string(int(plan.region.width())) + " x " + std::to_string(int(bin.wall_height_mm)) +
                             " mm region (their bounding boxes alone fill " +
                             std::to_string(int(count * mean_volume / (area * bin.wall_height_mm) * 100)) + "% of it)");
  return plan;
}

// The model of a dropped part, chosen by the mix's weights from the part's own stream.
int choose_model(const std::vector<PartSpec>& mix, double total_weight, CounterRng& rng) {
  double pick = rng.uniform() * total_weight;
  int model = 0;
  while (model + 1 < static_cast<int>(mix.size()) && pick >= mix[model].weight) pick -= mix[model++].weight;
  return model;
}

struct LivePart {
  int handle;
  int drop_index;
};

// A part falling faster than this is still on its way down from an earlier batch.
constexpr double kFallingMmS = 100.0;

bool falling(const PhysicsWorld& world, int handle) {
  return world.body(handle).getLinearVelocity().z() < btScalar(-kFallingMmS * kBulletUnitsPerMm);
}

// Adds `to_drop` parts above the bin: each at a random pose from its own stream, its centre at a
// random point of the region (kept one radius from the walls where the region allows), as low as
// it can start: its bounding sphere above the drop level (the rim, or the top of the highest part
// in the bin that is not falling, plus the drop height) and clear of the spheres of the parts
// dropped before it in this batch and of the parts still falling from earlier batches.
// The level ignores falling parts: measured from the highest live part, as it was, each batch
// started above the previous one while that was still in the air, and the heights compounded
// (300 parts in the tote: the fifth batch fell from 1.9 m, hit the pile at 6 m/s, threw parts out
// of the bin and took 2308 steps to settle).
void drop_batch(const PileConfig& config, const DropPlan& plan, int to_drop, PhysicsWorld& world,
                std::vector<LivePart>& live, int& next_drop, std::uint64_t scene_key) {
  struct Sphere {
    Eigen::Vector3d centre;
    double radius;
  };
  std::vector<Sphere> spheres;
  double level = config.bin.wall_height_mm;
  for (const auto& l : live) {
    const Eigen::Vector3d centre = world.pose(l.handle).translation().cast<double>();
    const double radius = plan.radius[world.model_of(l.handle)];
    if (falling(world, l.handle)) spheres.push_back({centre, radius});
    else level = std::max(level, centre.z() + radius);
  }
  level += config.drop_height_mm;
  double total_weight = 0;
  for (const auto& spec : config.parts) total_weight += spec.weight;
  constexpr double kGapMm = 0.5;
  for (int j = 0; j < to_drop; ++j) {
    const int drop_index = next_drop++;
    CounterRng rng(derive_key(scene_key, static_cast<std::uint64_t>(drop_index)));
    const int model = choose_model(config.parts, total_weight, rng);
    const Eigen::Quaterniond rotation = random_rotation(rng);
    const double r = plan.radius[model];
    const BinRegion& g = plan.region;
    const double mx = std::min(r, g.length() / 2), my = std::min(r, g.width() / 2);
    Eigen::Vector3d c(rng.uniform(g.x0 + mx, g.x1 - mx), rng.uniform(g.y0 + my, g.y1 - my), level + r);
    // The lowest free height: the level itself or the top of one of the spheres above which it
    // would overlap another (the highest of those tops clears them all, so one always does).
    auto lift = [&](const Sphere& s) {  // how far above s the centre must be; 0 = no overlap in xy
      const double need = r + s.radius + kGapMm, dxy2 = (c.head<2>() - s.centre.head<2>()).squaredNorm();
      return dxy2 >= need * need ? 0.0 : std::sqrt(need * need - dxy2);
    };
    auto clears = [&](double z) {
      for (const auto& s : spheres)
        // (The tolerance: a height on top of a sphere may round to just inside it.)
        if (std::abs(z - s.centre.z()) < lift(s) - 1e-6) return false;
      return true;
    };
    if (!clears(c.z())) {
      double best = std::numeric_limits<double>::infinity();
      for (const auto& s : spheres) {
        const double h = lift(s), z = s.centre.z() + h;
        if (h > 0 && z >= c.z() && z < best && clears(z)) best = z;
      }
      c.z() = best;
    }
    spheres.push_back({c, r});
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = rotation.toRotationMatrix();
    pose.translation() = c;
    live.push_back({world.add_part(model, pose), drop_index});
  }
}

// Parts that ended outside the bin leave the world; returns how many.
int remove_fallen(const BinConfig& bin, int compartment, const std::vector<Part>& models, PhysicsWorld& world,
                  std::vector<LivePart>& live) {
  std::vector<LivePart> kept;
  int fallen = 0;
  for (const auto& l : live) {
    if (part_inside_bin(bin, models[world.model_of(l.handle)], world.pose(l.handle), compartment)) {
      kept.push_back(l);
    } else {
      world.remove_part(l.handle);
      ++fallen;
    }
  }
  live = std::move(kept);
  return fallen;
}

std::vector<PlacedPart> placed_parts(const PhysicsWorld& world, const std::vector<LivePart>& live) {
  std::vector<PlacedPart> parts;
  for (const auto& l : live) {
    PlacedPart placed;
    placed.model = world.model_of(l.handle);
    placed.drop_index = l.drop_index;
    placed.pose = world.pose(l.handle);
    placed.linear_speed_mm_s = float(world.net_linear_speed_mm_s(l.handle));
    placed.angular_speed_rad_s = float(world.net_angular_speed_rad_s(l.handle));
    parts.push_back(placed);
  }
  return parts;
}

// Drops parts of the mix into `world` (which holds `live`) until config.count rest in the region:
// batches of plan.batch parts, each batch given the time to fall (the drop height plus two of the
// largest parts, and a little more to land) before the next; then the pile settles and parts that
// ended outside the region are replaced, in up to max_drop_waves waves. Drop indices start at
// `next_drop`. Returns the pile without its statistics.
Pile fill_bin(const PileConfig& config, const std::vector<Part>& models, PhysicsWorld& world, std::vector<LivePart>& live,
              int next_drop, std::uint64_t key) {
  const DropPlan plan = drop_plan(config.bin, config.compartment, config.parts, models, config.count);
  const double largest = *std::max_element(plan.radius.begin(), plan.radius.end());
  const double fall_s = std::sqrt(2.0 * (config.drop_height_mm + 4.0 * largest) / config.physics.gravity_mm_s2) + 0.05;
  const int fall_steps = static_cast<int>(std::ceil(fall_s / config.physics.time_step_s));
  Pile pile;
  for (int wave = 0; wave < config.physics.max_drop_waves; ++wave) {
    int to_drop = config.count - static_cast<int>(live.size());
    if (to_drop <= 0) break;
    pile.dropped += to_drop;
    while (to_drop > 0) {
      const int n = std::min(to_drop, plan.batch);
      drop_batch(config, plan, n, world, live, next_drop, key);
      to_drop -= n;
      if (to_drop > 0) {
        world.step(fall_steps);
        pile.steps += fall_steps;
      }
    }
    const auto settled = world.settle();
    pile.steps += settled.steps;
    pile.settled = settled.settled;
    pile.fell_out += remove_fallen(config.bin, config.compartment, models, world, live);
  }
  pile.parts = placed_parts(world, live);
  return pile;
}

// How many of the mesh's triangles the vertical line through (x, y) crosses; `xy` holds its vertices
// at their pose, projected onto the floor.
int vertical_crossings(const sensor::TriangleMesh& mesh, const std::vector<Eigen::Vector2f>& xy, float x, float y) {
  int crossings = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector2f a = xy[t[0]] - Eigen::Vector2f(x, y), b = xy[t[1]] - Eigen::Vector2f(x, y),
                          c = xy[t[2]] - Eigen::Vector2f(x, y);
    auto cross = [](const Eigen::Vector2f& u, const Eigen::Vector2f& v) { return u.x() * v.y() - u.y() * v.x(); };
    const float s0 = cross(a, b), s1 = cross(b, c), s2 = cross(c, a);
    if ((s0 > 0 && s1 > 0 && s2 > 0) || (s0 < 0 && s1 < 0 && s2 < 0)) ++crossings;
  }
  return crossings;
}

}  // namespace

PileStats pile_stats(const BinConfig& bin, const PhysicsConfig& physics, const std::vector<Part>& models,
                     const std::vector<PlacedPart>& parts, int compartment) {
  PileStats stats;
  stats.parts = static_cast<int>(parts.size());
  if (parts.empty()) return stats;
  // Layers: vertical lines around the region's centre.
  const Eigen::Vector2d centre = bin_region(bin, compartment).centre();
  std::vector<std::vector<Eigen::Vector2f>> xy(parts.size());
  std::vector<Eigen::Vector2f> lo(parts.size()), hi(parts.size());
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const auto& mesh = models[parts[i].model].mesh;
    lo[i] = Eigen::Vector2f::Constant(1e30f), hi[i] = Eigen::Vector2f::Constant(-1e30f);
    for (const auto& v : mesh.vertices) {
      const Eigen::Vector2f p = (parts[i].pose * v).head<2>();
      xy[i].push_back(p);
      lo[i] = lo[i].cwiseMin(p), hi[i] = hi[i].cwiseMax(p);
    }
  }
  std::vector<double> counts;
  for (int gy = -2; gy <= 2; ++gy)
    for (int gx = -2; gx <= 2; ++gx) {
      const float x = float(centre.x() + 4.0 * gx), y = float(centre.y() + 4.0 * gy);
      int count = 0;
      for (std::size_t i = 0; i < parts.size(); ++i) {
        if (x < lo[i].x() || x > hi[i].x() || y < lo[i].y() || y > hi[i].y()) continue;
        if (vertical_crossings(models[parts[i].model].mesh, xy[i], x, y) > 0) ++count;
      }
      counts.push_back(count);
    }
  stats.layers_at_centre = median(counts);
  // Support: contacts between parts' collision shapes in a fresh world holding the pile.
  PhysicsWorld world(bin, physics, models);
  for (const auto& p : parts) world.add_part(p.model, p.pose.cast<double>());
  world.world().performDiscreteCollisionDetection();
  std::vector<bool> supported(parts.size(), false);
  btDispatcher& dispatcher = *world.world().getDispatcher();
  constexpr double kTouchMm = 0.5, kUpwardZ = 0.5;  // cos 60 degrees
  for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold& manifold = *dispatcher.getManifoldByIndexInternal(m);
    const auto a = world.part_of(*manifold.getBody0()), b = world.part_of(*manifold.getBody1());
    if (!a || !b) continue;
    for (int c = 0; c < manifold.getNumContacts(); ++c) {
      const btManifoldPoint& point = manifold.getContactPoint(c);
      if (point.getDistance() > btScalar(kTouchMm * kBulletUnitsPerMm)) continue;
      // The normal on body 1 points from body 1 towards body 0.
      if (point.m_normalWorldOnB.z() > kUpwardZ) supported[*a] = true;
      if (point.m_normalWorldOnB.z() < -kUpwardZ) supported[*b] = true;
    }
  }
  stats.resting_on_parts = double(std::count(supported.begin(), supported.end(), true)) / double(parts.size());
  return stats;
}

nlohmann::json to_json(const PileStats& s) {
  return {{"layers_at_centre", s.layers_at_centre}, {"resting_on_parts", s.resting_on_parts}, {"parts", s.parts}};
}

Eigen::Quaterniond random_rotation(CounterRng& rng) {
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const double t1 = 2.0 * std::numbers::pi * u2, t2 = 2.0 * std::numbers::pi * u3;
  return Eigen::Quaterniond(b * std::cos(t2), a * std::sin(t1), a * std::cos(t1), b * std::sin(t2)).normalized();
}

bool part_inside_bin(const BinConfig& bin, const Part& part, const Eigen::Isometry3f& pose, int compartment) {
  constexpr float tolerance_mm = 0.5f;  // contact margins let parts touch walls a little deep
  const BinRegion r = bin_region(bin, compartment);
  const float x0 = float(r.x0) - tolerance_mm, x1 = float(r.x1) + tolerance_mm;
  const float y0 = float(r.y0) - tolerance_mm, y1 = float(r.y1) + tolerance_mm;
  for (const auto& v : part.mesh.vertices) {
    const Eigen::Vector3f w = pose * v;
    if (w.x() < x0 || w.x() > x1 || w.y() < y0 || w.y() > y1 || w.z() < -tolerance_mm) return false;
  }
  return true;
}

void PileConfig::validate(const std::string& source, const std::string& path) const {
  auto name = [&](const std::string& key) { return json::describe(source, json::join_path(path, key)); };
  bin.validate(source, json::join_path(path, "bin"));
  if (parts.empty()) throw Error(name("parts"), "the part mix is empty");
  for (std::size_t i = 0; i < parts.size(); ++i) datasets::validate(parts[i], name("parts[" + std::to_string(i) + "]"));
  if (count < 1 || count > 2000) throw Error(name("count"), "must be in [1, 2000], got " + std::to_string(count));
  if (compartment < 0 || compartment >= compartment_count(bin))
    throw Error(name("compartment"), "must be in [0, " + std::to_string(compartment_count(bin) - 1) + "] (the bin has " +
                                         std::to_string(compartment_count(bin)) + " compartments)");
  if (!std::isfinite(drop_height_mm) || drop_height_mm < 0)
    throw Error(name("drop_height_mm"), "must be a non-negative number of mm");
  physics.validate(source, json::join_path(path, "physics"));
}

Pile pile_parts(const PileConfig& config, const std::vector<Part>& models, std::uint64_t scene_key) {
  if (models.size() != config.parts.size())
    throw Error("pile", "got " + std::to_string(models.size()) + " part models for " +
                            std::to_string(config.parts.size()) + " part specs");
  PhysicsWorld world(config.bin, config.physics, models);
  std::vector<LivePart> live;
  Pile pile = fill_bin(config, models, world, live, 0, scene_key);
  pile.stats = pile_stats(config.bin, config.physics, models, pile.parts, config.compartment);
  return pile;
}

Pile resettle_pile(const BinConfig& bin, const PhysicsConfig& physics, const std::vector<Part>& models,
                   const std::vector<PlacedPart>& parts, const std::vector<int>& removed) {
  std::vector<bool> taken(parts.size(), false);
  for (const int i : removed) {
    if (i < 0 || i >= static_cast<int>(parts.size()))
      throw Error("resettle", "no part " + std::to_string(i) + " to remove (the pile has " + std::to_string(parts.size()) + ")");
    taken[i] = true;
  }
  PhysicsWorld world(bin, physics, models);
  std::vector<LivePart> live;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (taken[i]) continue;
    if (parts[i].model < 0 || parts[i].model >= static_cast<int>(models.size()))
      throw Error("resettle", "part " + std::to_string(i) + " has no model " + std::to_string(parts[i].model));
    live.push_back({world.add_part(parts[i].model, parts[i].pose.cast<double>()), parts[i].drop_index});
  }
  Pile pile;
  const auto settled = world.settle();
  pile.steps = settled.steps;
  pile.settled = settled.settled;
  pile.fell_out = remove_fallen(bin, -1, models, world, live);
  pile.parts = placed_parts(world, live);
  pile.stats = pile_stats(bin, physics, models, pile.parts);
  return pile;
}

Pile refill_pile(const PileConfig& config, const std::vector<Part>& models, const std::vector<PlacedPart>& parts,
                 std::uint64_t key) {
  if (models.size() != config.parts.size())
    throw Error("refill", "got " + std::to_string(models.size()) + " part models for " +
                              std::to_string(config.parts.size()) + " part specs");
  PhysicsWorld world(config.bin, config.physics, models);
  std::vector<LivePart> live;
  int next_drop = 0;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].model < 0 || parts[i].model >= static_cast<int>(models.size()))
      throw Error("refill", "part " + std::to_string(i) + " has no model " + std::to_string(parts[i].model));
    live.push_back({world.add_part(parts[i].model, parts[i].pose.cast<double>()), parts[i].drop_index});
    next_drop = std::max(next_drop, parts[i].drop_index + 1);
  }
  return fill_bin(config, models, world, live, next_drop, key);
}

sensor::Scene make_scene(const BinConfig& bin, const std::vector<Part>& models, const Pile& pile) {
  sensor::Scene scene;
  scene.meshes.push_back(make_bin_mesh(bin));
  for (const auto& m : models) scene.meshes.push_back(m.mesh);
  scene.instances.push_back({0, Eigen::Isometry3f::Identity(), kBinInstanceId});
  int id = 1;
  for (const auto& p : pile.parts) scene.instances.push_back({p.model + 1, p.pose, id++});
  return scene;
}

nlohmann::json to_json(const PileConfig& pile) {
  nlohmann::json parts = nlohmann::json::array();
  for (const auto& spec : pile.parts) parts.push_back(to_json(spec));
  return {{"bin", to_json(pile.bin)},
          {"parts", parts},
          {"count", pile.count},
          {"compartment", pile.compartment},
          {"drop_height_mm", pile.drop_height_mm},
          {"physics", to_json(pile.physics)}};
}

PileConfig pile_from_json(const nlohmann::json& j, const std::string& source, const std::string& path) {
  PileConfig pile;
  json::ObjectReader r(j, source, path);
  if (const auto* v = r.find("bin")) pile.bin = bin_from_json(*v, source, r.path("bin"), pile.bin);
  if (const auto* v = r.find("parts")) {
    if (!v->is_array()) throw Error(r.where("parts"), "must be an array of parts");
    pile.parts.clear();
    for (std::size_t i = 0; i < v->size(); ++i)
      pile.parts.push_back(part_spec_from_json((*v)[i], source, r.path("parts") + "[" + std::to_string(i) + "]"));
  }
  r.read("count", pile.count).read("compartment", pile.compartment).read("drop_height_mm", pile.drop_height_mm);
  if (const auto* v = r.find("physics")) pile.physics = physics_from_json(*v, source, r.path("physics"));
  r.finish();
  pile.validate(source, path);
  return pile;
}

}  // namespace fge::datasets
