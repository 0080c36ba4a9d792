// Gripper descriptions (JSON) and their contact / collision masks (paper section III-B,
// ALGORITHM.md section 2). What is shared by every type lives here: the keys every description
// has (name, type, target, the contact rule, period_rad), and the rasteriser that turns any
// type's regions (gripper_type.h) into masks. A mask pixel is set when its centre, mapped back
// into the gripper frame, lies inside a shape.
//
// Boundary rule: contact regions are open (a pixel centre exactly on the edge of the gap is not
// in the gap), collision regions are closed (touching a finger is colliding). So the two never
// share a pixel, and both are conservative.

#include "fge/pipeline/gripper.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"
#include "fge/pipeline/gripper_type.h"

namespace fge::pipeline {
namespace {

constexpr int kMaxContactMinCount = 1 << 24;
constexpr int kMaxOrientations = 4096;

std::string fmt(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}

// The checks every description shares, whatever its type.
void validate_common(const GripperDescription& g, const std::string& source) {
  require_non_negative_mm(g.depth_mm, "depth_mm", source);
  if (g.target == TargetFunction::multi_finger) {
    if (g.contact_min_count < 1 || g.contact_min_count > kMaxContactMinCount)
      throw Error(json::describe(source, "contact_min_count"), "must be between 1 and " +
                                                                   std::to_string(kMaxContactMinCount) + ", got " +
                                                                   std::to_string(g.contact_min_count));
  } else if (!std::isfinite(g.contact_ratio) || !(g.contact_ratio > 0.0) || g.contact_ratio > 1.0) {
    throw Error(json::describe(source, "contact_ratio"), "must be in (0, 1], got " + fmt(g.contact_ratio));
  }
  require_non_negative_mm(g.collision_margin_mm, "collision_margin_mm", source, 100.0);
  // 0 = the type's default; otherwise one full turn at most.
  if (!std::isfinite(g.period_rad) || g.period_rad < 0.0 || g.period_rad > 2.0 * std::numbers::pi + 1e-9)
    throw Error(json::describe(source, "period_rad"), "must be in (0, 2 pi], got " + fmt(g.period_rad));
}

// ---------------------------------------------------------------------------------------------
// Stages of build_gripper_model.

void check_build_arguments(double pitch_mm, int orientations, const std::string& source) {
  if (!std::isfinite(pitch_mm) || !(pitch_mm > 0.0))
    throw Error("pitch_mm", "must be positive, got " + fmt(pitch_mm) + " (for " + source + ")");
  if (orientations < 1 || orientations > kMaxOrientations)
    throw Error("orientations", "must be between 1 and " + std::to_string(kMaxOrientations) + ", got " +
                                    std::to_string(orientations));
}

// theta_i = period * i / N.
std::vector<double> orientation_angles(double period, int orientations) {
  std::vector<double> thetas;
  for (int i = 0; i < orientations; ++i) thetas.push_back(period * i / orientations);
  return thetas;
}

double contact_width(const GripperRegions& regions) {
  double lo = 0.0, hi = 0.0;
  bool first = true;
  for (const GripperShape& s : regions.contact) {
    const auto [a, b] = s.extent_along_closing_mm();
    lo = first ? a : std::min(lo, a);
    hi = first ? b : std::max(hi, b);
    first = false;
  }
  return hi - lo;
}

// Half-size of a square that holds every shape at every angle, from a rotation-invariant bound
// on their reach; throws before anything too large is allocated.
int mask_bound(const GripperRegions& regions, double collision_margin_mm, double pitch_mm, int max_mask_px,
               const std::string& source) {
  double reach = 0.0;
  for (const GripperShape& s : regions.contact) reach = std::max(reach, s.reach_mm());
  for (const GripperShape& s : regions.collision) reach = std::max(reach, s.reach_mm() + collision_margin_mm);
  const double bound_px = reach / pitch_mm;
  // Loose pre-check before allocating the bound square (any mask reaches >= bound_px / sqrt 2).
  if (!(bound_px < max_mask_px))
    throw Error(source, "needs masks of about " + fmt(2.0 * bound_px) + " px at pitch " + fmt(pitch_mm) +
                            " mm/px, more than max_mask_px = " + std::to_string(max_mask_px));
  return static_cast<int>(std::ceil(bound_px)) + 1;
}

// Maps every pixel centre of a (2R+1)^2 mask back into the gripper frame (mm) and asks whether
// it lies in the region. A collision region (closed) is grown by `margin_mm`; the pixels the
// margin adds give way to the contact region `exclude` (open), so the margin never takes a pixel
// from the contact mask, and margin 0 is the bare region.
kernels::Mask rasterise(const std::vector<GripperShape>& region, bool closed, int radius, double theta,
                        double pitch_mm, double margin_mm = 0.0, const std::vector<GripperShape>* exclude = nullptr) {
  const int side = 2 * radius + 1;
  kernels::Mask mask(side, side, 0);
  const double c = std::cos(theta), s = std::sin(theta);
  for (int y = 0; y < side; ++y) {
    const double dy = (y - radius) * pitch_mm;
    for (int x = 0; x < side; ++x) {
      const double dx = (x - radius) * pitch_mm;
      // Inverse of the header's convention.
      const double gx = c * dx - s * dy;
      const double gy = -s * dx - c * dy;
      bool in = false;
      for (const GripperShape& shape : region)
        if (shape.contains(gx, gy, closed)) {
          in = true;
          break;
        }
      if (!in && margin_mm > 0.0) {
        for (const GripperShape& shape : region)
          if (shape.within(gx, gy, margin_mm)) {
            in = true;
            break;
          }
        if (in && exclude)
          for (const GripperShape& shape : *exclude)
            if (shape.contains(gx, gy, false)) {
              in = false;
              break;
            }
      }
      mask(x, y) = in ? 1 : 0;
    }
  }
  return mask;
}

// Half-size of the smallest centred square holding every set pixel of the mask.
int tight_radius(const kernels::Mask& m) {
  const int r0 = m.width() / 2;
  int r = 0;
  for (int y = 0; y < m.height(); ++y)
    for (int x = 0; x < m.width(); ++x)
      if (m(x, y)) r = std::max({r, std::abs(x - r0), std::abs(y - r0)});
  return r;
}

// The centred (2 radius + 1)^2 window of a square mask: crops, or pads with zeros.
kernels::Mask recentre(const kernels::Mask& m, int radius) {
  const int r0 = m.width() / 2;
  const int side = 2 * radius + 1;
  kernels::Mask out(side, side, 0);
  for (int y = 0; y < side; ++y) {
    const int sy = y - radius + r0;
    if (sy < 0 || sy >= m.height()) continue;
    for (int x = 0; x < side; ++x) {
      const int sx = x - radius + r0;
      if (sx >= 0 && sx < m.width()) out(x, y) = m(sx, sy);
    }
  }
  return out;
}

std::int32_t count_set(const kernels::Mask& m) {
  std::int32_t n = 0;
  for (std::uint8_t b : m.pixels()) n += b;
  return n;
}

// Rasterises both regions at every angle, each cropped to its own tight square at once (memory
// stays N small masks); returns the common radius. Stacks are in orientation order.
int rasterise_orientations(const GripperModel& model, int bound, int max_mask_px, const std::string& source,
                           std::vector<kernels::Mask>& contact, std::vector<kernels::Mask>& collision) {
  int radius = 0;
  auto keep = [&](std::vector<kernels::Mask>& stack, const kernels::Mask& raster) {
    const int r = tight_radius(raster);
    if (2 * r + 1 > max_mask_px)
      throw Error(source, "needs " + std::to_string(2 * r + 1) + " px masks at pitch " + fmt(model.pitch_mm) +
                              " mm/px, more than max_mask_px = " + std::to_string(max_mask_px));
    radius = std::max(radius, r);
    stack.push_back(recentre(raster, r));
  };
  const bool has_collision = !model.regions.collision.empty();
  for (double theta : model.thetas) {
    keep(contact, rasterise(model.regions.contact, false, bound, theta, model.pitch_mm));
    if (has_collision) {
      const double margin = model.description.collision_margin_mm;
      keep(collision, rasterise(model.regions.collision, true, bound, theta, model.pitch_mm, margin,
                                margin > 0.0 ? &model.regions.contact : nullptr));
    }
  }
  return radius;
}

// Pads every mask to the common size, checks no region vanished, and sets the contact areas and
// thresholds: t_min (eq. 13) or S_t (eq. 14).
void finish_masks(GripperModel& model, int radius, std::vector<kernels::Mask>& contact,
                  std::vector<kernels::Mask>& collision, const std::string& source) {
  const GripperDescription& g = model.description;
  for (int i = 0; i < model.orientations(); ++i) {
    kernels::Mask contact_mask = recentre(contact[i], radius);
    const std::int32_t area = count_set(contact_mask);
    if (area == 0)
      throw Error(source, "the contact region has no pixel at pitch " + fmt(model.pitch_mm) + " mm/px (theta = " +
                              fmt(model.thetas[i]) + "): the gripper is smaller than a pixel");
    if (!collision.empty()) {
      kernels::Mask collision_mask = recentre(collision[i], radius);
      if (count_set(collision_mask) == 0)
        throw Error(source, "the collision region has no pixel at pitch " + fmt(model.pitch_mm) +
                                " mm/px (theta = " + fmt(model.thetas[i]) + ")");
      model.collision.push_back(std::move(collision_mask));
    }
    model.contact.push_back(std::move(contact_mask));
    model.contact_area.push_back(area);
    // The tolerance keeps 0.9 * 100 at 90, not 91.
    model.contact_threshold.push_back(
        g.target == TargetFunction::multi_finger
            ? g.contact_min_count
            : std::max<std::int32_t>(1, static_cast<std::int32_t>(std::ceil(g.contact_ratio * area - 1e-9))));
  }
}

// Image offset (pixels) of a gripper-frame point (mm) at angle theta (header convention).
Eigen::Vector2d to_image(const Eigen::Vector2d& p, double theta, double pitch_mm) {
  const double c = std::cos(theta), s = std::sin(theta);
  return {(p.x() * c - p.y() * s) / pitch_mm, -(p.x() * s + p.y() * c) / pitch_mm};
}

}  // namespace

// =============================================================================================

const char* to_string(TargetFunction t) { return t == TargetFunction::vacuum ? "vacuum" : "multi_finger"; }

void GripperDescription::throw_wrong_parameters() const {
  throw Error(describe(*this), parameters ? "its parameters are not those of the type asked for (it is a " + type +
                                                " gripper)"
                                          : "has no parameters (build it with its type's builder or from JSON)");
}

std::string describe(const GripperDescription& g) {
  return g.name.empty() ? "gripper (" + g.type + ")" : "gripper '" + g.name + "'";
}

void validate(const GripperDescription& g, const std::string& source) {
  if (g.type.empty()) throw Error(json::describe(source, "type"), "missing");
  const GripperType& type = find_gripper_type(g.type);
  if (!g.parameters) throw Error(source, "a " + g.type + " gripper without its parameters");
  type.validate(g, source);
  validate_common(g, source);
}

GripperDescription gripper_from_json(const nlohmann::json& j, const std::string& source, const std::string& folder) {
  json::ObjectReader r(j, source);
  GripperDescription g;
  r.require("type", g.type);
  const std::vector<std::string> known = gripper_type_names();
  if (std::find(known.begin(), known.end(), g.type) == known.end()) {
    std::string list;
    for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
    throw Error(r.where("type"), "unknown gripper type '" + g.type + "' (known types: " + list + ")");
  }
  const GripperType& type = find_gripper_type(g.type);
  g.name = g.type;
  r.read("name", g.name);
  // The target: from the type unless given.
  if (r.has("target"))
    r.choice("target", g.target, {{"multi_finger", TargetFunction::multi_finger}, {"vacuum", TargetFunction::vacuum}});
  else
    g.target = type.default_target(r);
  type.read(r, folder, g);
  // The contact rule belongs to the target function.
  const bool multi = g.target == TargetFunction::multi_finger;
  const char* rule = multi ? "contact_min_count" : "contact_ratio";
  const char* other = multi ? "contact_ratio" : "contact_min_count";
  if (r.has(other))
    throw Error(r.where(other), std::string("does not apply to a gripper scored as ") + to_string(g.target) +
                                    " (it takes " + rule + ")");
  if (multi) r.read("contact_min_count", g.contact_min_count);
  else r.read("contact_ratio", g.contact_ratio);
  r.read("collision_margin_mm", g.collision_margin_mm);
  if (r.has("period_rad")) {
    r.read("period_rad", g.period_rad);
    if (!(g.period_rad > 0.0)) throw Error(r.where("period_rad"), "must be positive, got " + fmt(g.period_rad));
  }
  // Keys starting with '_' are notes, like "comment".
  for (const auto& item : j.items())
    if (item.key().starts_with('_')) r.find(item.key());
  r.finish();
  validate(g, source);
  return g;
}

GripperDescription load_gripper(const std::string& path) {
  return gripper_from_json(json::read_file(path), path, std::filesystem::path(path).parent_path().string());
}

nlohmann::json to_json(const GripperDescription& g) {
  nlohmann::json j;
  j["name"] = g.name;
  j["type"] = g.type;
  j["target"] = to_string(g.target);
  find_gripper_type(g.type).write(g, j);
  if (g.target == TargetFunction::multi_finger) j["contact_min_count"] = g.contact_min_count;
  else j["contact_ratio"] = g.contact_ratio;
  // A pad has no collision region: the margin is only recorded where it can matter.
  if (g.target == TargetFunction::multi_finger || g.collision_margin_mm != GripperDescription::kDefaultCollisionMarginMm)
    j["collision_margin_mm"] = g.collision_margin_mm;
  if (g.period_rad > 0.0) j["period_rad"] = g.period_rad;
  return j;
}

int GripperModel::radius_px() const {
  int r = 0;
  for (const auto* stack : {&contact, &collision})
    for (const kernels::Mask& m : *stack) r = std::max({r, (m.width() - 1) / 2, (m.height() - 1) / 2});
  return r;
}

GripperModel build_gripper_model(const GripperDescription& g, double pitch_mm, int orientations,
                                 int max_mask_px) {
  const std::string source = describe(g);
  validate(g, source);
  check_build_arguments(pitch_mm, orientations, source);
  const GripperType& type = find_gripper_type(g.type);

  GripperModel model;
  model.description = g;
  model.pitch_mm = pitch_mm;
  model.description.period_rad = g.period_rad > 0.0 ? g.period_rad : type.default_period(g);
  model.thetas = orientation_angles(model.description.period_rad, orientations);
  model.regions = type.regions(g);
  if (model.regions.contact.empty()) throw Error(source, "its type gives it no contact region");
  model.contact_width_mm = contact_width(model.regions);

  const int bound = mask_bound(model.regions, g.collision_margin_mm, pitch_mm, max_mask_px, source);
  std::vector<kernels::Mask> contact, collision;
  const int radius = rasterise_orientations(model, bound, max_mask_px, source, contact, collision);
  finish_masks(model, radius, contact, collision, source);
  return model;
}

GripperOutline gripper_outline(const GripperModel& model, double theta) {
  GripperOutline out;
  auto outline = [&](const std::vector<GripperShape>& shapes, std::vector<std::vector<Eigen::Vector2d>>& polys) {
    for (const GripperShape& s : shapes)
      for (std::vector<Eigen::Vector2d>& poly : s.outline_mm()) {
        for (Eigen::Vector2d& p : poly) p = to_image(p, theta, model.pitch_mm);
        polys.push_back(std::move(poly));
      }
  };
  outline(model.regions.contact, out.contact);
  outline(model.regions.collision, out.collision);
  return out;
}

}  // namespace fge::pipeline
