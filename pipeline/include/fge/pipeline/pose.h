#pragma once
// From a peak in the depth map to a gripper pose (paper eq. 2-7 and 15, ALGORITHM.md section 6).
//
//   X_s = (x - c_x) Z_s / f_x,  Y_s = (y - c_y) Z_s / f_y,  Z_s = depth at the peak   (eq. 15)
//   t_h = R_sh X_s + t_sh + [0, 0, d]                                                  (eq. 6)
//   C   = theta + theta_offset                                                        (eq. 4, 7)
//
// The hand's rotation: its approach axis is the sensor's optical axis and its closing axis is
// the image direction of theta (from +x towards -y as displayed), turned by theta_offset about
// the approach axis. Seen from the sensor's frame (x right, y down, z away) that is a rotation
// of -C about +z, so R_h = R_sh * Rz_sensor(-C). With the identity calibration the world frame
// is the sensor frame.

#include <string>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "fge/core/camera.h"

namespace fge::pipeline {

struct HandEyeCalibration {
  Eigen::Matrix3d R_sh = Eigen::Matrix3d::Identity();  // sensor -> world rotation
  Eigen::Vector3d t_sh = Eigen::Vector3d::Zero();      // mm
  double theta_offset = 0.0;                           // rad
};

// {"R_sh": [[...],[...],[...]], "t_sh": [x, y, z], "theta_offset": rad}; every key optional.
// Throws fge::Error naming `path` for unreadable JSON, wrong shapes or a non-rotation R_sh.
HandEyeCalibration load_calibration(const std::string& path);
HandEyeCalibration calibration_from_json(const nlohmann::json& j, const std::string& source);
nlohmann::json to_json(const HandEyeCalibration& c);

struct GraspPose {
  Eigen::Vector3d sensor_mm;   // X_s
  Eigen::Vector3d world_mm;    // t_h
  Eigen::Matrix3d world_rotation;  // R_h
  double yaw_rad = 0.0;        // C = theta + theta_offset
};

GraspPose grasp_pose(double x, double y, double theta, double depth_mm, double d_mm,
                     const CameraIntrinsics& camera, const HandEyeCalibration& calibration);

}  // namespace fge::pipeline
