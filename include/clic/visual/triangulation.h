#pragma once
/// Triangulation of a landmark from its observations (unit bearings) in cameras of known pose.
#include <Eigen/Geometry>
#include <optional>
#include <vector>

namespace clic::visual {

/// The point nearest, in the least-squares sense, to every ray x = c_i + s d_i, with d_i = R_w_ci f_i:
///   x = (sum_i (I - d_i d_i^T))^-1 sum_i (I - d_i d_i^T) c_i.
/// nullopt for fewer than 2 rays or (nearly) parallel rays (the system's smallest eigenvalue
/// below 1e-9 of its largest).
std::optional<Eigen::Vector3d> TriangulateRays(const std::vector<Eigen::Isometry3d>& T_w_c,
                                               const std::vector<Eigen::Vector3d>& bearings);

/// The largest angle (rad) between two of the rays in the world frame.
double MaxRayAngle(const std::vector<Eigen::Isometry3d>& T_w_c, const std::vector<Eigen::Vector3d>& bearings);

}  // namespace clic::visual
