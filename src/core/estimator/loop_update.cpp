// Loop closure in the estimator (loop.enable): after each window, a verification finished by the
// LoopCloser is applied (the control points, the keyscans, a prior re-anchored at the corrected
// states and the local map rebuilt) or a candidate's is started.
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <chrono>

#include "clic/estimator/estimator.h"

namespace clic::estimator {
namespace {

using Clock = std::chrono::steady_clock;

/// T' = delta * T for a control point (world-frame correction).
void Correct(const Eigen::Isometry3d& delta, Eigen::Quaterniond* q, Eigen::Vector3d* p) {
  const Eigen::Quaterniond dq(delta.linear());
  *q = (dq * *q).normalized();
  *p = delta * *p;
}

}  // namespace

void Estimator::UpdateLoop(int64_t now_ns) {
  if (loops_.Busy()) {
    auto finished = loops_.Poll();
    if (!finished) return;
    const loop::LoopCorrection& c = finished->correction;
    const auto wall_start = finished->wall_start;
    const int64_t windows = timing_.windows - finished->windows_at_start;
    const std::vector<loop::Keyscan>& keyscans = loops_.Keyscans();
    if (!c.accepted && c.icp.within_noise) {
      ++timing_.loop_within_noise;
      log_.Debug("loop confirmed, nothing to correct: keyscan ", c.current, " against ", c.match, " (correction ",
                 c.icp.correction_m, " m, ", c.icp.correction_rad, " rad)");
      return;
    }
    if (!c.accepted) {
      ++timing_.loop_refusals;
      log_.Info("loop candidate refused: keyscan ", c.current, " (", NsToSec(keyscans[c.current].t_ns - grid_.t0_ns),
                " s) against ", c.match, " (", NsToSec(keyscans[c.match].t_ns - grid_.t0_ns), " s): ", c.icp.reason,
                " (rms ", c.icp.rms, " m, ", c.icp.inlier_ratio * 100.0, " % on planes, correction ", c.icp.correction_m,
                " m, ", c.icp.correction_rad, " rad)");
      return;
    }
    const auto t_apply = Clock::now();
    ApplyLoop(c, now_ns);
    Timing::Loop e;
    e.t_ns = now_ns;
    e.current_ns = keyscans[c.current].t_ns;
    e.match_ns = keyscans[c.match].t_ns;
    e.p_current = keyscans[c.current].T_w_i.translation();
    e.p_match = keyscans[c.match].T_w_i.translation();
    e.rms = c.icp.rms;
    e.inlier_ratio = c.icp.inlier_ratio;
    e.correction_m = c.icp.correction_m;
    e.correction_rad = c.icp.correction_rad;
    e.icp_s = c.icp_s;
    e.graph_s = c.graph_s;
    e.spline_s = c.spline_s;
    e.apply_s = SecondsSince(t_apply);
    e.wall_s = SecondsSince(wall_start);
    e.windows_meanwhile = static_cast<int>(windows);
    timing_.loops.push_back(e);
    log_.Info("loop closed: keyscan ", c.current, " (", NsToSec(e.current_ns - grid_.t0_ns), " s) with ", c.match, " (",
              NsToSec(e.match_ns - grid_.t0_ns), " s, ", keyscans[c.current].path_m - keyscans[c.match].path_m,
              " m before): corrected by ", e.correction_m, " m, ", e.correction_rad, " rad (ICP rms ", e.rms, " m, ",
              e.inlier_ratio * 100.0, " % on planes); ICP ", e.icp_s, " s, pose graph ", e.graph_s, " s, spline ",
              e.spline_s, " s, applied in ", e.apply_s, " s; ", e.windows_meanwhile, " windows solved meanwhile");
    return;
  }
  if (!loops_.Start(now_ns, *trajectory_, timing_.windows)) return;
  ++timing_.loop_candidates;
  if (!o_.loop.async) UpdateLoop(now_ns);  // deferred: computed and applied now
}

void Estimator::ApplyLoop(const loop::LoopCorrection& c, int64_t now_ns) {
  spline::CubicTrajectory& traj = *trajectory_;
  // The control points: the corrected range, and every later one by the current keyscan's correction.
  for (int64_t k = c.first_knot; k <= c.last_knot; ++k) {
    traj.RotationKnot(k) = c.rotation_knots[static_cast<size_t>(k - c.first_knot)];
    traj.PositionKnot(k) = c.position_knots[static_cast<size_t>(k - c.first_knot)];
  }
  for (int64_t k = c.last_knot + 1; k < static_cast<int64_t>(traj.NumKnots()); ++k) {
    Correct(c.delta, &traj.RotationKnot(k), &traj.PositionKnot(k));
  }
  loops_.Correct(c);  // the keyscans
  // The prior was linearized at the old states: dropped. The blocks it held (the control points
  // the next window shares with the past, the biases, the offsets) keep an anchor: uncorrelated,
  // at their corrected values, with the prior's marginal standard deviations.
  if (prior_) {
    std::vector<factor::PriorBlock> blocks = prior_->Blocks();
    for (factor::PriorBlock& b : blocks) b.x0.assign(b.address, b.address + b.size);
    const Eigen::MatrixXd& S = prior_->SqrtInformation();
    const Eigen::MatrixXd H = S.transpose() * S;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H);
    const double floor = std::max(1e-12, 1e-9 * es.eigenvalues().maxCoeff());
    Eigen::VectorXd inv = es.eigenvalues();
    for (int i = 0; i < inv.size(); ++i) inv[i] = inv[i] > floor ? 1.0 / inv[i] : 0.0;
    const Eigen::VectorXd var = (es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose()).diagonal();
    Eigen::VectorXd w(var.size());
    for (int i = 0; i < var.size(); ++i) w[i] = var[i] > 0.0 ? 1.0 / std::sqrt(var[i]) : 0.0;
    prior_ = std::make_unique<factor::PriorFactor>(std::move(blocks), Eigen::MatrixXd(w.asDiagonal()),
                                                   Eigen::VectorXd::Zero(w.size()));
  }
  smoothing_.clear();  // their linearization points moved too
  if (visual_) visual_->MoveAnchors(c.delta);  // held anchors of far landmarks
  // The local map again, from the corrected keyscans around the current position.
  const auto now_pose = traj.PoseAt(std::min(now_ns, traj.MaxTimeNs()));
  lidar::LocalMap& map = mapper_.ResetMap();
  const double r_sq = o_.map.radius * o_.map.radius;
  for (const loop::Keyscan& k : loops_.Keyscans()) {
    if (now_pose && (k.T_w_i.translation() - now_pose->p_w_b).squaredNorm() > r_sq) continue;
    map.AddKeyscan(k.t_ns, k.T_w_i, loop::WorldPoints(k));
  }
}

void Estimator::FinishLoops() {
  if (!loops_.Busy() || !trajectory_) return;
  loops_.Wait();
  UpdateLoop(WindowStart(next_window_));
}

std::vector<spline::TimedPose> Estimator::CorrectedPoses() const {
  return trajectory_ ? output_.Again(*trajectory_) : std::vector<spline::TimedPose>{};
}

}  // namespace clic::estimator
