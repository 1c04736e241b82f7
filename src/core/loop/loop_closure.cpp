#include "clic/loop/loop_closure.h"

#include <algorithm>
#include <chrono>

#include "clic/loop/pose_graph.h"
#include "clic/loop/spline_correction.h"

namespace clic::loop {
namespace {

using Clock = std::chrono::steady_clock;

spline::Pose ToPose(const Eigen::Isometry3d& T) {
  spline::Pose p;
  p.q_w_b = Eigen::Quaterniond(T.linear()).normalized();
  p.p_w_b = T.translation();
  return p;
}

Eigen::Isometry3d ToIsometry(const spline::Pose& p) { return Eigen::Translation3d(p.p_w_b) * p.q_w_b; }

}  // namespace

LoopCorrection CloseLoop(const std::vector<Keyscan>& keyscans, int current, int match,
                         const spline::CubicTrajectory& trajectory, const LoopOptions& o) {
  LoopCorrection c;
  c.current = current;
  c.match = match;
  auto t = Clock::now();
  c.icp = VerifyLoop(keyscans, current, match, o);
  c.icp_s = SecondsSince(t);
  if (!c.icp.accepted) return c;

  // Stage 1: the keyscans from the candidate's submap to the current one. The submap's are the
  // reference (held); the loop edge says where the current one is relative to the candidate.
  t = Clock::now();
  c.graph_first = std::max(0, match - o.submap_half_width);
  const int held_last = std::min(current - o.min_index_gap, match + o.submap_half_width);
  std::vector<spline::Pose> poses;
  for (int k = c.graph_first; k <= current; ++k) poses.push_back(ToPose(keyscans[static_cast<size_t>(k)].T_w_i));
  OdometryEdgeOptions odo;
  odo.rotation_sigma = o.odometry_sigma_rad;
  odo.translation_sigma = o.odometry_sigma_m;
  odo.scale_with_distance = true;
  std::vector<PoseGraphEdge> edges = OdometryEdges(poses, odo);
  // The rotation residual is in the current keyscan's frame: about the world's vertical there
  // (yaw) loop_sigma_rad, about the two horizontal axes (tilt) loop_sigma_tilt_rad.
  Matrix6d loop_info = SqrtInfoFromSigmas(o.loop_sigma_rad, o.loop_sigma_m);
  const Eigen::Vector3d up = c.icp.T_w_i.linear().transpose() * Eigen::Vector3d::UnitZ();
  loop_info.topLeftCorner<3, 3>() = up * up.transpose() / o.loop_sigma_rad +
                                    (Eigen::Matrix3d::Identity() - up * up.transpose()) / o.loop_sigma_tilt_rad;
  PoseGraphEdge loop_edge = MakeEdge(match - c.graph_first, current - c.graph_first, poses[match - c.graph_first],
                                     ToPose(c.icp.T_w_i), loop_info);
  loop_edge.is_loop = true;
  edges.push_back(loop_edge);
  std::vector<int> fixed;
  for (int k = c.graph_first; k <= held_last; ++k) fixed.push_back(k - c.graph_first);
  PoseGraphSummary graph;
  if (!OptimizePoseGraph(&poses, edges, fixed, &graph)) {
    c.icp.reason = "the pose graph failed";
    return c;
  }
  c.graph_iterations = graph.iterations;
  c.graph_s = SecondsSince(t);

  // Stage 2: the control points from the last held keyscan on follow the corrected poses.
  t = Clock::now();
  spline::CubicTrajectory corrected = trajectory;
  const int64_t t_held = keyscans[static_cast<size_t>(held_last)].t_ns;
  const int64_t t_current = keyscans[static_cast<size_t>(current)].t_ns;
  const auto first = corrected.ControlPointRange(t_held);
  const auto last = corrected.ControlPointRange(t_current);
  if (!first || !last) {
    c.icp.reason = "the loop's ends are outside the trajectory";
    return c;
  }
  std::vector<TimedCorrectedPose> targets;
  for (int k = held_last; k <= current; ++k) {
    targets.push_back({keyscans[static_cast<size_t>(k)].t_ns, poses[static_cast<size_t>(k - c.graph_first)]});
  }
  c.first_knot = first->second + 1;  // the held keyscan's own knots stay
  c.last_knot = last->second;
  SplineCorrectionOptions so;
  SplineCorrectionSummary ss;
  if (c.first_knot > c.last_knot || !CorrectSpline(&corrected, c.first_knot, c.last_knot, targets, so, &ss)) {
    c.icp.reason = "the spline correction failed";
    return c;
  }
  for (int64_t k = c.first_knot; k <= c.last_knot; ++k) {
    c.rotation_knots.push_back(corrected.RotationKnot(k));
    c.position_knots.push_back(corrected.PositionKnot(k));
  }
  // The keyscans as the corrected spline has them (what the rebuilt map is made of).
  for (int k = c.graph_first; k <= current; ++k) {
    const int64_t tk = keyscans[static_cast<size_t>(k)].t_ns;
    const auto p = corrected.PoseAt(tk);
    c.keyscan_poses.push_back(k > held_last && p ? ToIsometry(*p) : keyscans[static_cast<size_t>(k)].T_w_i);
  }
  c.delta = c.keyscan_poses.back() * keyscans[static_cast<size_t>(current)].T_w_i.inverse();
  c.spline_s = SecondsSince(t);
  c.accepted = true;
  return c;
}

}  // namespace clic::loop
