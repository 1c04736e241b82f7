#pragma once
/// Motion compensation with the continuous-time trajectory (paper Sec. V-A1): every point is
/// moved from the LiDAR pose at its own time to the LiDAR pose at a reference time (the scan
/// start), p_ref = T_L(t_ref)^-1 T_L(t) p with T_L(t) = T_W_I(t) T_I_L.
#include <Eigen/Geometry>
#include <vector>

#include "clic/common/types.h"
#include "clic/spline/trajectory.h"

namespace clic::lidar {

/// Points in the LiDAR frame at t_ref_ns; points whose time is outside the trajectory are
/// clamped to its range (counted in *clamped if given). Returns an empty vector if t_ref is
/// outside the trajectory.
std::vector<Eigen::Vector3d> Deskew(const std::vector<LidarPoint>& points, const spline::CubicTrajectory& T_w_i,
                                    const Eigen::Isometry3d& T_i_l, int64_t t_ref_ns, size_t* clamped = nullptr);

/// World-frame points, each transformed with the pose at its own time (clamped like Deskew);
/// `origins` (optional) gets the LiDAR's origin at each point's time.
std::vector<Eigen::Vector3d> ToWorld(const std::vector<LidarPoint>& points, const spline::CubicTrajectory& T_w_i,
                                     const Eigen::Isometry3d& T_i_l, size_t* clamped = nullptr,
                                     std::vector<Eigen::Vector3d>* origins = nullptr);

}  // namespace clic::lidar
