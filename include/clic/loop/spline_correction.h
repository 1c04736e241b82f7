#pragma once
/// Loop closure, stage 2 of the two-stage continuous-time trajectory correction (paper Sec. V-C3,
/// from CLINS [17]): the pose graph (pose_graph.h) has corrected the keyscan poses; this bends the
/// spline's knots in [first_knot, last_knot] so that the spline passes through them while keeping
/// its local shape. Residuals, all on knots <= last_knot:
///   (a) factor::AbsolutePoseFactor at each corrected pose:  [Log(R_m^T R(t)); p(t) - p_m];
///   (b) factor::AngularVelocityFactor at sample times:  w(t) - w_orig(t), the gyro shape;
///   (c) factor::BodyVelocityFactor at the same times:  R^T(t) v(t) - R_orig^T(t) v_orig(t), the
///       body-frame velocity, which a rigid correction of the world frame leaves unchanged.
/// Knots before first_knot that these residuals touch are held; knots after last_knot are not in
/// the problem (the caller moves them rigidly, with the correction of the loop's end).
///
/// Before the solve, each knot k in range is moved by the world correction
/// Delta(t) = T_corr(t) T_orig(t)^-1 interpolated between the corrected poses (slerp and lerp in
/// time, held beyond the first and last one) at the knot's centre time t = KnotTimeNs(k) - dt
/// (a cubic knot's basis function peaks one spacing before its knot time):
///   R_k <- R_Delta R_k,  p_k <- R_Delta p_k + p_Delta,
/// so the solve starts near the corrected trajectory.
#include <string>
#include <vector>

#include "clic/spline/trajectory.h"

namespace clic::loop {

struct TimedCorrectedPose {
  int64_t t_ns = 0;   ///< a time in the spline's range (a keyscan's)
  spline::Pose pose;  ///< the corrected T_w_b at t_ns (stage 1's output)
};

struct SplineCorrectionOptions {
  /// Sigmas of a corrected pose: rotation (rad) and position (m).
  double rotation_sigma = 1e-3;
  double position_sigma = 1e-3;
  /// Sigmas of the shape terms as densities of the continuous costs
  ///   int |w - w_orig|^2 / sigma_w^2 dt  and  int |R^T v - (R^T v)_orig|^2 / sigma_v^2 dt,
  /// in rad/s sqrt(s) and m/s sqrt(s): a sample standing for dt_s seconds gets sigma / sqrt(dt_s),
  /// so the balance with the poses does not depend on the knot spacing or samples_per_segment.
  /// A constant rate error sigma_w over one second costs as much as one rotation_sigma at a pose.
  /// The velocity is the looser one: a drift that grows in time changes the body-frame velocity
  /// too (by R^T (dR_D/dt p + dt_D/dt) for a world drift (R_D, t_D)), and through R^T v that
  /// difference would pull the rotation.
  double angular_velocity_sigma = 0.01;
  double velocity_sigma = 0.2;
  /// Shape samples in each segment, at u = (i + 1/2) / n. (Not at u = 0: there the cubic spline's
  /// rate and velocity are blind to knots that zig-zag, (+a, -a, +a, ...).) With 2, the last knots,
  /// which only the last segment sees, keep the velocity at the range's end less well (measured in
  /// the test: 0.048 m/s off there against 0.022 m/s with 3 or 4).
  int samples_per_segment = 3;
  /// Apply the interpolated correction to the knots before the solve.
  bool initialize = true;
  /// Levenberg-Marquardt iterations at most, and the relative cost decrease that stops it.
  int max_iterations = 30;
  double function_tolerance = 1e-10;
  /// Threads of the Ceres solve.
  int threads = 1;
};

struct SplineCorrectionSummary {
  int num_targets = 0;          ///< corrected poses used
  int num_targets_skipped = 0;  ///< outside the time range of the problem's residuals
  int num_samples = 0;          ///< shape sample times
  int num_knots = 0;            ///< knots moved (last - first + 1)
  int iterations = 0;           ///< LM iterations
  double initial_cost = 0.0;    ///< 0.5 sum |r|^2 after the initial guess
  double final_cost = 0.0;
  double solve_time_s = 0.0;    ///< wall time of ceres::Solve
  bool converged = false;       ///< Ceres reported convergence
  /// Largest distance of the corrected spline from the used targets after the solve.
  double max_rotation_error_rad = 0.0;
  double max_position_error_m = 0.0;
  std::string message;          ///< why the solve stopped, or what was wrong with the input
};

/// Corrects the knots [first_knot, last_knot] of *traj towards `targets` (any order). Returns
/// false, the spline untouched, if the range is not 0 <= first_knot <= last_knot < NumKnots() with
/// last_knot >= 3 (one whole segment), if no target lies in the time range of the residuals
/// (segments max(0, first_knot - 3) .. last_knot - 3), or if Ceres finds no usable solution.
bool CorrectSpline(spline::CubicTrajectory* traj, int64_t first_knot, int64_t last_knot,
                   const std::vector<TimedCorrectedPose>& targets, const SplineCorrectionOptions& options,
                   SplineCorrectionSummary* summary);

}  // namespace clic::loop
