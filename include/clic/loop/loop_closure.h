#pragma once
/// One loop closure, from a candidate to the corrected control points (paper Sec. V-C3, CLINS's
/// two-stage continuous-time correction): verification (loop_detector.h); stage 1, a pose graph
/// over the keyscans from the candidate's submap to the current one with their odometry edges
/// and the loop edge (the submap's keyscans held); stage 2, the spline's control points between
/// the loop ends moved to follow the corrected keyscan poses, the angular velocities and the
/// body-frame velocities of the odometry keeping its shape. It works on copies (the keyscans and
/// the spline as they were when it started), so it can run beside the odometry; the estimator
/// applies the result (knots after the corrected range: the correction of the current keyscan).
#include <Eigen/Geometry>

#include <vector>

#include "clic/loop/loop_detector.h"
#include "clic/spline/trajectory.h"

namespace clic::loop {

struct LoopCorrection {
  int current = -1, match = -1;
  IcpResult icp;
  bool accepted = false;
  /// The corrected control points first_knot .. last_knot.
  int64_t first_knot = 0, last_knot = -1;
  std::vector<Eigen::Quaterniond> rotation_knots;
  std::vector<Eigen::Vector3d> position_knots;
  /// World-frame correction T_new * T_old^-1 of the current keyscan's pose: for the knots after
  /// last_knot and the keyscans after the current one.
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  /// The keyscans' corrected poses, match_first .. current (the pose graph's nodes).
  int graph_first = 0;
  std::vector<Eigen::Isometry3d> keyscan_poses;
  double end_error_before_m = 0.0;  ///< |T_current^-1 T_current_aligned| translation before stage 1
  double icp_s = 0.0, graph_s = 0.0, spline_s = 0.0;
  int graph_iterations = 0;
};

/// Verifies the candidate and, if accepted, computes the correction on a copy of the spline.
LoopCorrection CloseLoop(const std::vector<Keyscan>& keyscans, int current, int match,
                         const spline::CubicTrajectory& trajectory, const LoopOptions& o);

}  // namespace clic::loop
