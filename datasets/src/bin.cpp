#include "fge/datasets/bin.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "fge/core/error.h"
#include "fge/core/json.h"

namespace fge::datasets {

void BinConfig::validate(const std::string& source, const std::string& path) const {
  auto name = [&](const char* key) { return json::describe(source, json::join_path(path, key)); };
  if (compartments_x < 1 || compartments_x > 20) throw Error(name("compartments_x"), "must be in [1, 20]");
  if (compartments_y < 1 || compartments_y > 20) throw Error(name("compartments_y"), "must be in [1, 20]");
  if (!std::isfinite(divider_thickness_mm) || divider_thickness_mm <= 0.0)
    throw Error(name("divider_thickness_mm"), "must be a positive number of mm");
  if ((compartments_x - 1) * divider_thickness_mm >= inner_length_mm ||
      (compartments_y - 1) * divider_thickness_mm >= inner_width_mm)
    throw Error(name("compartments_x"), "the dividers leave no room for compartments");
  auto positive = [&](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0)
      throw Error(json::describe(source, json::join_path(path, name)), "must be a positive number of mm");
  };
  positive(inner_length_mm, "inner_length_mm");
  positive(inner_width_mm, "inner_width_mm");
  positive(wall_height_mm, "wall_height_mm");
  positive(wall_thickness_mm, "wall_thickness_mm");
  positive(floor_thickness_mm, "floor_thickness_mm");
}

std::vector<BinBox> bin_boxes(const BinConfig& b) {
  const double L = b.inner_length_mm, W = b.inner_width_mm, H = b.wall_height_mm, t = b.wall_thickness_mm;
  const double outer_length = L + 2 * t, outer_width = W + 2 * t;
  std::vector<BinBox> boxes;
  boxes.push_back({{0, 0, -b.floor_thickness_mm / 2}, {outer_length / 2, outer_width / 2, b.floor_thickness_mm / 2}});
  for (const double side : {-1.0, 1.0}) {
    boxes.push_back({{0, side * (W + t) / 2, H / 2}, {outer_length / 2, t / 2, H / 2}});  // long walls
    boxes.push_back({{side * (L + t) / 2, 0, H / 2}, {t / 2, W / 2, H / 2}});             // short walls
  }
  // Dividers: those across x span the inner width; those across y fill the gaps between them.
  const double d = b.divider_thickness_mm;
  for (int i = 1; i < b.compartments_x; ++i) {
    const double x = bin_region(b, i - 1).x1 + d / 2;
    boxes.push_back({{x, 0, H / 2}, {d / 2, W / 2, H / 2}});
  }
  for (int j = 1; j < b.compartments_y; ++j)
    for (int i = 0; i < b.compartments_x; ++i) {
      const BinRegion below = bin_region(b, (j - 1) * b.compartments_x + i);
      boxes.push_back({{0.5 * (below.x0 + below.x1), below.y1 + d / 2, H / 2}, {below.length() / 2, d / 2, H / 2}});
    }
  return boxes;
}

int compartment_count(const BinConfig& bin) { return bin.compartments_x * bin.compartments_y; }

BinRegion bin_region(const BinConfig& b, int compartment) {
  const double L = b.inner_length_mm, W = b.inner_width_mm, d = b.divider_thickness_mm;
  if (compartment == -1) return {-L / 2, -W / 2, L / 2, W / 2};
  if (compartment < 0 || compartment >= compartment_count(b))
    throw Error("bin", "no compartment " + std::to_string(compartment) + " (the bin has " +
                           std::to_string(compartment_count(b)) + ")");
  const int ix = compartment % b.compartments_x, iy = compartment / b.compartments_x;
  const double cl = (L - (b.compartments_x - 1) * d) / b.compartments_x, cw = (W - (b.compartments_y - 1) * d) / b.compartments_y;
  const double x0 = -L / 2 + ix * (cl + d), y0 = -W / 2 + iy * (cw + d);
  return {x0, y0, x0 + cl, y0 + cw};
}

sensor::TriangleMesh make_bin_mesh(const BinConfig& bin) {
  sensor::TriangleMesh mesh;
  mesh.name = "bin";
  // Corner k has bit 0 -> +x, bit 1 -> +y, bit 2 -> +z; faces listed counter-clockwise from outside.
  static const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& box : bin_boxes(bin)) {
    const int base = static_cast<int>(mesh.vertices.size());
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d s((k & 1) ? 1 : -1, (k & 2) ? 1 : -1, (k & 4) ? 1 : -1);
      mesh.vertices.push_back((box.centre + s.cwiseProduct(box.half_extents)).cast<float>());
    }
    for (const auto& f : faces) {
      mesh.triangles.emplace_back(base + f[0], base + f[1], base + f[2]);
      mesh.triangles.emplace_back(base + f[0], base + f[2], base + f[3]);
    }
  }
  return mesh;
}

bool inside_bin(const BinConfig& bin, const Eigen::Vector3d& p, double height_above_rim_mm) {
  return std::abs(p.x()) < bin.inner_length_mm / 2 && std::abs(p.y()) < bin.inner_width_mm / 2 && p.z() > 0.0 &&
         p.z() < bin.wall_height_mm + height_above_rim_mm;
}

nlohmann::json to_json(const BinConfig& b) {
  return {{"inner_length_mm", b.inner_length_mm},       {"inner_width_mm", b.inner_width_mm},
          {"wall_height_mm", b.wall_height_mm},         {"wall_thickness_mm", b.wall_thickness_mm},
          {"floor_thickness_mm", b.floor_thickness_mm}, {"compartments_x", b.compartments_x},
          {"compartments_y", b.compartments_y},         {"divider_thickness_mm", b.divider_thickness_mm}};
}

BinConfig bin_from_json(const nlohmann::json& j, const std::string& source, const std::string& path, const BinConfig& base) {
  BinConfig b = base;
  json::ObjectReader r(j, source, path);
  r.read("inner_length_mm", b.inner_length_mm)
      .read("inner_width_mm", b.inner_width_mm)
      .read("wall_height_mm", b.wall_height_mm)
      .read("wall_thickness_mm", b.wall_thickness_mm)
      .read("floor_thickness_mm", b.floor_thickness_mm)
      .read("compartments_x", b.compartments_x)
      .read("compartments_y", b.compartments_y)
      .read("divider_thickness_mm", b.divider_thickness_mm)
      .finish();
  b.validate(source, path);
  return b;
}

}  // namespace fge::datasets
