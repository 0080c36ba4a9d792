#include "fge/analysis/judge_metrics.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace fge::analysis {

double antipodal_angle_deg(const Eigen::Vector3d& p1, const Eigen::Vector3d& n1, const Eigen::Vector3d& p2,
                           const Eigen::Vector3d& n2) {
  const Eigen::Vector3d d = p2 - p1;
  const double length = d.norm();
  if (!(length > 0) || !(n1.norm() > 0) || !(n2.norm() > 0)) return 90.0;
  double worst = 0;
  for (const Eigen::Vector3d* n : {&n1, &n2}) {
    const double c = std::clamp(std::abs(n->dot(d)) / (n->norm() * length), 0.0, 1.0);
    worst = std::max(worst, std::acos(c));
  }
  return worst * 180.0 / std::numbers::pi;
}

std::optional<double> force_closure_mu(double antipodal_angle_deg) {
  if (!(antipodal_angle_deg < 90.0)) return std::nullopt;
  const double needed = std::tan(antipodal_angle_deg * std::numbers::pi / 180.0);
  for (const double mu : kForceClosureFrictions)
    if (needed <= mu * (1 + 1e-12)) return mu;
  return std::nullopt;
}

double seal_score(const std::vector<std::optional<double>>& ring_heights_mm, double radius_mm) {
  const std::size_t n = ring_heights_mm.size();
  if (n < 3) return 0.0;
  std::vector<double> h;
  for (const auto& v : ring_heights_mm) {
    if (!v) return 0.0;  // an empty bin: the ring cannot close
    h.push_back(*v);
  }
  const double ideal = 2.0 * radius_mm * std::sin(std::numbers::pi / double(n));
  double deform = 1.0;
  for (std::size_t j = 0; j < n; ++j) {
    const double dh = h[j] - h[(j + n - 1) % n];
    deform = std::min(deform, ideal / std::sqrt(ideal * ideal + dh * dh));
  }
  double mean = 0;
  for (const double v : h) mean += v;
  mean /= double(n);
  double mse_mm2 = 0;
  for (const double v : h) mse_mm2 += (v - mean) * (v - mean);
  mse_mm2 /= double(n);
  const double fit = std::exp(-1e5 * mse_mm2 * 1e-6);  // SuctionNet's 1e5 is per m^2
  return fit * deform;
}

double suction_bending_resistance_n_m(double vacuum_pressure_kpa, double radius_mm) {
  const double r = radius_mm * 1e-3;
  return vacuum_pressure_kpa * 1e3 * std::numbers::pi * r * r * r;
}

double wrench_score(const Eigen::Vector3d& centre_of_mass_mm, double mass_kg, const Eigen::Vector3d& contact_mm,
                    const Eigen::Vector3d& cup_axis, double gravity_m_s2, double resistance_n_m) {
  const Eigen::Vector3d lever = (centre_of_mass_mm - contact_mm) * 1e-3;
  const Eigen::Vector3d force(0, 0, -mass_kg * gravity_m_s2);
  const Eigen::Vector3d torque = lever.cross(force);
  const Eigen::Vector3d axis = cup_axis.normalized();
  const double bending = (torque - torque.dot(axis) * axis).norm();
  if (!(resistance_n_m > 0)) return 0.0;
  return 1.0 - std::min(1.0, bending / resistance_n_m);
}

void AgreementCounts::add(const Judgement& j) { add(is_pick(j.outcome), j.analytic.analytic_success); }

void AgreementCounts::add(bool picked, bool good) {
  (picked ? (good ? both_success : physics_only) : (good ? analytic_only : both_fail)) += 1;
}

void AgreementCounts::merge(const AgreementCounts& o) {
  both_success += o.both_success;
  physics_only += o.physics_only;
  analytic_only += o.analytic_only;
  both_fail += o.both_fail;
}

std::optional<double> AgreementCounts::agreement() const {
  if (total() == 0) return std::nullopt;
  return double(both_success + both_fail) / double(total());
}

void AnalyticAgreement::add(const Judgement& j) { add(is_pick(j.outcome), j.analytic); }

void AnalyticAgreement::add(bool picked, const AnalyticScores& a) {
  combined.add(picked, a.analytic_success);
  if (a.seal_score) seal.add(picked, *a.seal_score > 0);
  if (a.wrench_score) wrench.add(picked, *a.wrench_score > 0);
}

void AnalyticAgreement::merge(const AnalyticAgreement& o) {
  combined.merge(o.combined);
  seal.merge(o.seal);
  wrench.merge(o.wrench);
}

}  // namespace fge::analysis
