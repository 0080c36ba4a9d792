#include "fge/pipeline/pose.h"

#include <cmath>
#include <fstream>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "fge/core/error.h"

namespace fge::pipeline {

HandEyeCalibration calibration_from_json(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) throw Error(source, "calibration must be a JSON object");
  for (const auto& [key, value] : j.items())
    if (key != "R_sh" && key != "t_sh" && key != "theta_offset" && key != "comment")
      throw Error(source, "unknown calibration key \"" + key + "\" (expected R_sh, t_sh, theta_offset)");
  HandEyeCalibration c;
  try {
    if (j.contains("R_sh")) {
      const auto& r = j.at("R_sh");
      if (!r.is_array() || r.size() != 3) throw Error(source, "R_sh must be a 3x3 array of rows");
      for (int i = 0; i < 3; ++i) {
        if (!r[i].is_array() || r[i].size() != 3) throw Error(source, "R_sh must be a 3x3 array of rows");
        for (int k = 0; k < 3; ++k) c.R_sh(i, k) = r[i][k].get<double>();
      }
      const double orthogonality = (c.R_sh * c.R_sh.transpose() - Eigen::Matrix3d::Identity()).norm();
      if (!c.R_sh.allFinite() || orthogonality > 1e-6 || std::fabs(c.R_sh.determinant() - 1.0) > 1e-6)
        throw Error(source, "R_sh is not a rotation matrix (orthonormal, determinant +1)");
    }
    if (j.contains("t_sh")) {
      const auto& t = j.at("t_sh");
      if (!t.is_array() || t.size() != 3) throw Error(source, "t_sh must be [x, y, z] in mm");
      for (int k = 0; k < 3; ++k) c.t_sh[k] = t[k].get<double>();
      if (!c.t_sh.allFinite()) throw Error(source, "t_sh must be finite");
    }
    c.theta_offset = j.value("theta_offset", 0.0);
    if (!std::isfinite(c.theta_offset)) throw Error(source, "theta_offset must be finite");
  } catch (const nlohmann::json::exception& e) {
    throw Error(source, std::string("calibration: ") + e.what());
  }
  return c;
}

HandEyeCalibration load_calibration(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path, "cannot open calibration file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path, std::string("malformed JSON: ") + e.what());
  }
  return calibration_from_json(j, path);
}

nlohmann::json to_json(const HandEyeCalibration& c) {
  nlohmann::json r = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) r.push_back({c.R_sh(i, 0), c.R_sh(i, 1), c.R_sh(i, 2)});
  return {{"R_sh", r}, {"t_sh", {c.t_sh.x(), c.t_sh.y(), c.t_sh.z()}}, {"theta_offset", c.theta_offset}};
}

GraspPose grasp_pose(double x, double y, double theta, double depth_mm, double d_mm,
                     const CameraIntrinsics& camera, const HandEyeCalibration& calibration) {
  GraspPose p;
  p.sensor_mm = {(x - camera.cx) * depth_mm / camera.fx, (y - camera.cy) * depth_mm / camera.fy, depth_mm};
  p.world_mm = calibration.R_sh * p.sensor_mm + calibration.t_sh + Eigen::Vector3d(0, 0, d_mm);
  p.yaw_rad = theta + calibration.theta_offset;
  const Eigen::Matrix3d rz_sensor = Eigen::AngleAxisd(-p.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.world_rotation = calibration.R_sh * rz_sensor;
  return p;
}

}  // namespace fge::pipeline
