#pragma once
/// Least-squares fit of a cubic split trajectory to timed poses (a ground-truth file, a motion
/// profile). Positions: one sparse linear solve. Rotations: Gauss-Newton on the SO(3) knots with
/// the spline's analytic Jacobians, residual r_k = Log(R_k^-1 R(t_k)), dr/d eps = Jr^-1(r).
#include <vector>

#include "clic/spline/trajectory.h"

namespace clic::spline {

struct TimedPose {
  int64_t t_ns = 0;
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();
};

struct FitOptions {
  /// Knot spacing of the fitted spline (ns).
  int64_t dt_ns = 30000000;
  /// Gauss-Newton iterations for the rotation knots (stops earlier when the step is below 1e-12).
  int max_iterations = 20;
  /// Weight of a second-difference regularizer on the position knots and of a damping term on the
  /// rotation steps, relative to the unit weight of one sample; keeps knots without samples defined.
  double regularization = 1e-8;
};

struct FitReport {
  size_t num_samples = 0;
  size_t num_knots = 0;
  int iterations = 0;
  double rms_position_m = 0.0;
  double max_position_m = 0.0;
  double rms_rotation_rad = 0.0;
  double max_rotation_rad = 0.0;
};

/// Fits a spline whose valid range starts at the first sample and covers the last one.
/// Requires at least 2 samples sorted by time with distinct stamps; returns nullopt otherwise.
std::optional<CubicTrajectory> FitTrajectory(const std::vector<TimedPose>& samples,
                                             const FitOptions& options, FitReport* report = nullptr);

/// Residual statistics of a trajectory against samples (samples outside its range are skipped).
FitReport EvaluateFit(const CubicTrajectory& trajectory, const std::vector<TimedPose>& samples);

}  // namespace clic::spline
