// The shapes gripper regions are made of (gripper_shape.h): the point test the rasteriser asks at
// every mask pixel, the reach that sizes the masks, and the outlines the overlay draws.

#include "fge/pipeline/gripper_shape.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace fge::pipeline {
namespace {

// Points on an edge in exact arithmetic decide alike at every angle, whatever the rounding.
constexpr double kEdgeMm = 1e-9;

std::vector<Eigen::Vector2d> circle(double cx, double cy, double r) {
  constexpr int kSides = 48;
  std::vector<Eigen::Vector2d> poly;
  for (int k = 0; k < kSides; ++k) {
    const double a = 2.0 * std::numbers::pi * k / kSides;
    poly.emplace_back(cx + r * std::cos(a), cy + r * std::sin(a));
  }
  return poly;
}

}  // namespace

GripperShape GripperShape::box(double cx, double cy, double axis, double half_a, double half_b) {
  GripperShape s;
  s.kind = Kind::box;
  s.cx = cx;
  s.cy = cy;
  s.axis = axis;
  s.cos_axis = std::cos(axis);
  s.sin_axis = std::sin(axis);
  s.half_a = half_a;
  s.half_b = half_b;
  return s;
}

GripperShape GripperShape::disk(double radius, double cx, double cy) {
  GripperShape s;
  s.kind = Kind::disk;
  s.cx = cx;
  s.cy = cy;
  s.r_out = radius;
  return s;
}

GripperShape GripperShape::annulus(double r_in, double r_out, double cx, double cy) {
  GripperShape s;
  s.kind = Kind::annulus;
  s.cx = cx;
  s.cy = cy;
  s.r_in = r_in;
  s.r_out = r_out;
  return s;
}

GripperShape GripperShape::picture(std::shared_ptr<const RasterShape> raster) {
  GripperShape s;
  s.kind = Kind::raster;
  s.raster = std::move(raster);
  return s;
}

bool GripperShape::contains(double gx, double gy, bool closed) const {
  const double px = gx - cx, py = gy - cy;
  auto within = [closed](double value, double limit) {
    return closed ? value <= limit + kEdgeMm : value < limit - kEdgeMm;
  };
  switch (kind) {
    case Kind::box: {
      const double u = px * cos_axis + py * sin_axis, v = -px * sin_axis + py * cos_axis;
      return within(std::abs(u), half_a) && within(std::abs(v), half_b);
    }
    case Kind::disk:
      return within(std::sqrt(px * px + py * py), r_out);
    case Kind::annulus: {
      const double r = std::sqrt(px * px + py * py);
      return within(r, r_out) && within(-r, -r_in);
    }
    case Kind::raster: {
      // Nearest neighbour: the picture pixel whose square holds the point.
      const RasterShape& m = *raster;
      const double u = m.cu + std::floor(gx / m.pitch_mm + 0.5);
      const double v = m.cv + std::floor(-gy / m.pitch_mm + 0.5);
      return u >= 0 && v >= 0 && u < m.bits.width() && v < m.bits.height() &&
             m.bits(static_cast<int>(u), static_cast<int>(v)) != 0;
    }
  }
  return false;
}

bool GripperShape::within(double gx, double gy, double margin_mm) const {
  if (!(margin_mm > 0.0)) return contains(gx, gy, true);
  const double px = gx - cx, py = gy - cy;
  const double limit = margin_mm + kEdgeMm;
  switch (kind) {
    case Kind::box: {
      const double u = px * cos_axis + py * sin_axis, v = -px * sin_axis + py * cos_axis;
      return std::hypot(std::max(std::abs(u) - half_a, 0.0), std::max(std::abs(v) - half_b, 0.0)) <= limit;
    }
    case Kind::disk:
      return std::hypot(px, py) - r_out <= limit;
    case Kind::annulus: {
      const double r = std::hypot(px, py);
      return r - r_out <= limit && r_in - r <= limit;
    }
    case Kind::raster: {
      // Any set picture pixel whose square comes within the margin of the point.
      const RasterShape& m = *raster;
      const double fu = gx / m.pitch_mm + m.cu, fv = -gy / m.pitch_mm + m.cv;  // picture coordinates
      const double reach = margin_mm / m.pitch_mm + 0.5;
      const int u0 = std::max(0, static_cast<int>(std::floor(fu - reach))),
                u1 = std::min(m.bits.width() - 1, static_cast<int>(std::ceil(fu + reach)));
      const int v0 = std::max(0, static_cast<int>(std::floor(fv - reach))),
                v1 = std::min(m.bits.height() - 1, static_cast<int>(std::ceil(fv + reach)));
      for (int v = v0; v <= v1; ++v)
        for (int u = u0; u <= u1; ++u) {
          if (!m.bits(u, v)) continue;
          const double du = std::max(std::abs(fu - u) - 0.5, 0.0), dv = std::max(std::abs(fv - v) - 0.5, 0.0);
          if (std::hypot(du, dv) * m.pitch_mm <= limit) return true;
        }
      return false;
    }
  }
  return false;
}

double GripperShape::reach_mm() const {
  switch (kind) {
    case Kind::box: return std::hypot(cx, cy) + std::hypot(half_a, half_b);
    case Kind::disk:
    case Kind::annulus: return std::hypot(cx, cy) + r_out;
    case Kind::raster: {
      // The far corner of every set pixel's square.
      const RasterShape& m = *raster;
      double best = 0.0;
      for (int v = 0; v < m.bits.height(); ++v)
        for (int u = 0; u < m.bits.width(); ++u)
          if (m.bits(u, v)) best = std::max(best, std::hypot(std::abs(u - m.cu) + 0.5, std::abs(v - m.cv) + 0.5));
      return best * m.pitch_mm;
    }
  }
  return 0.0;
}

std::pair<double, double> GripperShape::extent_along_closing_mm() const {
  switch (kind) {
    case Kind::box: {
      const double half = std::abs(cos_axis) * half_a + std::abs(sin_axis) * half_b;
      return {cx - half, cx + half};
    }
    case Kind::disk:
    case Kind::annulus: return {cx - r_out, cx + r_out};
    case Kind::raster: {
      const RasterShape& m = *raster;
      int lo = m.bits.width(), hi = -1;
      for (int v = 0; v < m.bits.height(); ++v)
        for (int u = 0; u < m.bits.width(); ++u)
          if (m.bits(u, v)) lo = std::min(lo, u), hi = std::max(hi, u);
      if (hi < 0) return {0.0, 0.0};
      return {(lo - m.cu - 0.5) * m.pitch_mm, (hi - m.cu + 0.5) * m.pitch_mm};
    }
  }
  return {0.0, 0.0};
}

std::vector<std::vector<Eigen::Vector2d>> GripperShape::outline_mm() const {
  std::vector<std::vector<Eigen::Vector2d>> polys;
  switch (kind) {
    case Kind::box: {
      std::vector<Eigen::Vector2d> poly;
      for (auto [a, b] : {std::pair{1.0, 1.0}, {-1.0, 1.0}, {-1.0, -1.0}, {1.0, -1.0}}) {
        const double u = a * half_a, v = b * half_b;
        poly.emplace_back(cx + u * cos_axis - v * sin_axis, cy + u * sin_axis + v * cos_axis);
      }
      polys.push_back(std::move(poly));
      break;
    }
    case Kind::disk: polys.push_back(circle(cx, cy, r_out)); break;
    case Kind::annulus:
      polys.push_back(circle(cx, cy, r_out));
      polys.push_back(circle(cx, cy, r_in));
      break;
    case Kind::raster: {
      // The outer contours of the set pixels (through their centres), mapped like the masks.
      const RasterShape& m = *raster;
      cv::Mat bits(m.bits.height(), m.bits.width(), CV_8U);
      for (int v = 0; v < m.bits.height(); ++v)
        for (int u = 0; u < m.bits.width(); ++u) bits.at<std::uint8_t>(v, u) = m.bits(u, v);
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(bits, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      for (const auto& contour : contours) {
        std::vector<Eigen::Vector2d> poly;
        for (const cv::Point& p : contour) poly.emplace_back((p.x - m.cu) * m.pitch_mm, -(p.y - m.cv) * m.pitch_mm);
        polys.push_back(std::move(poly));
      }
      break;
    }
  }
  return polys;
}

std::vector<GripperShape> radial_boxes(int count, double centre_radius, double radial, double tangential) {
  std::vector<GripperShape> boxes;
  for (int k = 0; k < count; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / count;
    boxes.push_back(GripperShape::box(centre_radius * std::cos(phi), centre_radius * std::sin(phi), phi, radial / 2.0,
                                      tangential / 2.0));
  }
  return boxes;
}

}  // namespace fge::pipeline
