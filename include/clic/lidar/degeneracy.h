#pragma once
/// How well a set of point-to-plane residuals constrains a pose: the information the residuals
/// carry about a small rotation and translation of the body, and the directions where it is weak
/// (a tunnel or a corridor along its axis, an open field along the ground and about the vertical).
///
/// Residual r = n . (R p + t) + d of a point p (body frame) on the plane (n, d). For the world-frame
/// perturbations R <- Exp(dtheta) R, t <- t + dt its Jacobian is [((R p) x n)^T, n^T]: the
/// translation block of J^T J sums n n^T (unit-free: the eigenvalue along a direction is how many
/// points' worth of normal lies along it), the rotation block sums (R p x n)(R p x n)^T (m^2). Each
/// block is analysed on its own (radians and metres do not compare), as in the localizability
/// analysis of Zhang et al., ICRA 2016 (solution remapping) and X-ICP (Tuna et al., 2023).
#include <Eigen/Core>

#include "clic/lidar/local_map.h"

namespace clic::lidar {

/// The weakest direction of one block of the information.
struct WeakDirection {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  ///< unit, world frame (sign arbitrary)
  double eigenvalue = 0.0;                          ///< information along it
  double ratio = 0.0;                               ///< eigenvalue / the block's largest one (0..1)
};

/// What a window's LiDAR residuals say about its pose.
struct Localizability {
  int points = 0;
  WeakDirection translation;  ///< along `axis` the translation is least constrained
  WeakDirection rotation;     ///< about `axis` the rotation is least constrained
  Eigen::Vector3d translation_eigenvalues = Eigen::Vector3d::Zero();  ///< ascending
  Eigen::Matrix3d translation_axes = Eigen::Matrix3d::Identity();     ///< their directions (columns)
  Eigen::Vector3d rotation_eigenvalues = Eigen::Vector3d::Zero();     ///< ascending
};

/// Accumulates the information of point-to-plane residuals about one pose.
class PlaneInformation {
 public:
  /// A residual of the point at `lever` (R p: the point relative to the body position, world
  /// frame) on a plane of unit normal n, weighted by w (1 / sigma^2, or 1 to count points).
  void Add(const Eigen::Vector3d& lever, const Eigen::Vector3d& n, double w = 1.0);
  /// The weakest translation and rotation directions (zero information if no point was added).
  Localizability Analyze() const;
  int Points() const { return points_; }
  const Eigen::Matrix<double, 6, 6>& Information() const { return info_; }

 private:
  Eigen::Matrix<double, 6, 6> info_ = Eigen::Matrix<double, 6, 6>::Zero();  ///< [rotation, translation]
  int points_ = 0;
};

/// The translation directions whose information is below min_ratio of the strongest one's (the
/// columns of an orthonormal 3 x k matrix, k = 0..2: a tunnel's axis; an open field's ground plane).
Eigen::Matrix<double, 3, Eigen::Dynamic> DegenerateTranslations(const Localizability& l, double min_ratio);

/// Keeps a residual out of directions the LiDAR cannot observe (solution remapping at the level
/// of the residual): a plane nearly parallel to them (the norm of its normal's components along
/// the orthonormal `axes` below max_cos: a tunnel's wall and floor, an open field's ground) loses
/// those components (renormalized) and is moved to pass through the foot of p_w on it, so that its
/// residual keeps its value and says nothing of a move along them; a plane facing them (the sparse
/// structure that does see along them) is returned as it is.
Plane RemoveAxes(const Plane& plane, const Eigen::Vector3d& p_w, const Eigen::Matrix<double, 3, Eigen::Dynamic>& axes,
                 double max_cos);

}  // namespace clic::lidar
