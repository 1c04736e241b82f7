#pragma once
/// Loop closure, stage 1 of the two-stage continuous-time trajectory correction (paper Sec. V-C3,
/// from CLINS [17]): a pose graph over the keyscan poses T_w_b, odometry edges between consecutive
/// poses and loop edges from the detector, solved with the poses in `fixed` held. Stage 2
/// (spline_correction.h) then bends the spline through the corrected poses.
///
/// Edge i -> j with the measured T_i_j = (dq, dp) and a 6x6 square-root information L, residual
/// order [rotation; translation] (factor::PoseGraphEdgeFactor):
///   r = L [Log(dR^T R_i^T R_j); R_i^T (p_j - p_i) - dp]
/// Rotations are on So3Manifold (right perturbation), as everywhere in the estimator.
#include <string>
#include <vector>

#include "clic/factor/loss.h"
#include "clic/factor/pose_factors.h"
#include "clic/spline/trajectory.h"

namespace clic::loop {

using Matrix6d = factor::Matrix6d;

struct PoseGraphEdge {
  int i = 0;  ///< index of the reference pose
  int j = 0;  ///< index of the other pose
  Eigen::Quaterniond dq = Eigen::Quaterniond::Identity();  ///< measured R_i_j
  Eigen::Vector3d dp = Eigen::Vector3d::Zero();            ///< measured p_i_j (in frame i)
  Matrix6d sqrt_info = Matrix6d::Identity();               ///< L, with L^T L the information
  /// A loop edge gets PoseGraphOptions::loop_loss; odometry edges are always quadratic.
  bool is_loop = false;
};

struct PoseGraphOptions {
  /// Robust loss on the loop edges ("none", "huber", "cauchy"; scale in whitened units). Mind that
  /// a loop edge starts with the whole drift as its residual: a Cauchy loss of small scale all but
  /// ignores it, Huber keeps pulling with a constant force.
  factor::LossOptions loop_loss{"none", 1.0};
  /// Levenberg-Marquardt iterations at most.
  int max_iterations = 100;
  /// Relative cost decrease below which the solve stops.
  double function_tolerance = 1e-10;
  /// Threads of the Ceres solve.
  int threads = 1;
};

struct PoseGraphSummary {
  int iterations = 0;          ///< LM iterations (Ceres' count, without the initial evaluation)
  double initial_cost = 0.0;   ///< 0.5 * sum |r|^2 (with losses) before
  double final_cost = 0.0;     ///< and after
  double solve_time_s = 0.0;   ///< wall time of ceres::Solve
  bool converged = false;      ///< Ceres reported convergence (not just an iteration limit)
  std::string message;         ///< why the solve stopped, or what was wrong with the input
};

/// Optimizes *poses under the edges; the poses whose indices are in `fixed` are held (if `fixed`
/// is empty, pose 0 is, to fix the gauge). Returns false, poses untouched, on an empty graph, an
/// edge or fixed index out of range, an edge i == j, an unknown loss, or an unusable Ceres
/// solution; summary (optional) says which.
bool OptimizePoseGraph(std::vector<spline::Pose>* poses, const std::vector<PoseGraphEdge>& edges,
                       const std::vector<int>& fixed, PoseGraphSummary* summary,
                       const PoseGraphOptions& options = PoseGraphOptions());

/// The square-root information of independent rotation (rad) and translation (m) sigmas.
Matrix6d SqrtInfoFromSigmas(double rotation_sigma, double translation_sigma);

/// The edge i -> j that the poses T_w_i, T_w_j themselves satisfy exactly.
PoseGraphEdge MakeEdge(int i, int j, const spline::Pose& T_w_i, const spline::Pose& T_w_j, const Matrix6d& sqrt_info);

struct OdometryEdgeOptions {
  /// Rotation sigma of one edge (rad), or per sqrt(metre) travelled with scale_with_distance.
  double rotation_sigma = 1e-3;
  /// Translation sigma of one edge (m), or per sqrt(metre) travelled with scale_with_distance.
  double translation_sigma = 1e-2;
  /// Odometry drift as a random walk in distance: sigma_edge = sigma * sqrt(max(d, min_distance_m)),
  /// d the edge's translation (m).
  bool scale_with_distance = false;
  /// Floor of d (m), so that edges of a standing robot keep a finite information.
  double min_distance_m = 0.1;
};

/// The odometry edges k -> k+1 of a chain, measured from the (drifting) poses themselves.
std::vector<PoseGraphEdge> OdometryEdges(const std::vector<spline::Pose>& poses, const OdometryEdgeOptions& options);

}  // namespace clic::loop
