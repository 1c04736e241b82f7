#include "clic/loop/spline_correction.h"

#include <ceres/problem.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "clic/factor/pose_factors.h"
#include "clic/factor/so3_manifold.h"
#include "sparse_lm.h"

namespace clic::loop {
namespace {

constexpr int kN = spline::CubicTrajectory::kOrder;

/// The segments whose residuals enter the problem: they touch a knot in range and none after it.
struct SegmentRange {
  int64_t first = 0;
  int64_t last = 0;
};

/// A target located on the original spline, with its world correction Delta = T_corr T_orig^-1.
struct LocatedTarget {
  int64_t t_ns = 0;
  spline::SegmentPosition sp;
  spline::Pose pose;   ///< the corrected pose
  spline::Pose delta;  ///< q = q_corr q_orig^-1, p = p_corr - q p_orig
};

/// The segment of t_ns within `range`; a time on the boundary after range.last counts as u = 1 of
/// range.last (Locate would give the next segment's u = 0, whose last knot is out of range).
std::optional<spline::SegmentPosition> LocateIn(const spline::CubicTrajectory& traj, int64_t t_ns, SegmentRange range) {
  auto sp = traj.Locate(t_ns);
  if (!sp) return std::nullopt;
  if (sp->segment == range.last + 1 && sp->u == 0.0) sp = spline::SegmentPosition{range.last, 1.0};
  if (sp->segment < range.first || sp->segment > range.last) return std::nullopt;
  return sp;
}

/// Targets in the problem's time range, sorted by time, with their corrections from the
/// original spline.
std::vector<LocatedTarget> LocateTargets(const spline::CubicTrajectory& traj, SegmentRange range,
                                         const std::vector<TimedCorrectedPose>& targets) {
  std::vector<LocatedTarget> out;
  for (const TimedCorrectedPose& target : targets) {
    const auto sp = LocateIn(traj, target.t_ns, range);
    if (!sp) continue;
    const Eigen::Quaterniond q_orig = traj.RotationSegment(*sp).Rotation();
    const Eigen::Vector3d p_orig = traj.PositionSegment(*sp).Position();
    LocatedTarget t{target.t_ns, *sp, target.pose, {}};
    t.pose.q_w_b.normalize();
    t.delta.q_w_b = (t.pose.q_w_b * q_orig.conjugate()).normalized();
    t.delta.p_w_b = t.pose.p_w_b - t.delta.q_w_b * p_orig;
    out.push_back(t);
  }
  std::sort(out.begin(), out.end(), [](const LocatedTarget& a, const LocatedTarget& b) { return a.t_ns < b.t_ns; });
  return out;
}

/// Delta at t_ns: slerp / lerp between the bracketing targets, held outside them.
spline::Pose CorrectionAt(const std::vector<LocatedTarget>& targets, int64_t t_ns) {
  if (t_ns <= targets.front().t_ns) return targets.front().delta;
  if (t_ns >= targets.back().t_ns) return targets.back().delta;
  const auto next = std::upper_bound(targets.begin(), targets.end(), t_ns,
                                     [](int64_t t, const LocatedTarget& a) { return t < a.t_ns; });
  const LocatedTarget& b = *next;
  const LocatedTarget& a = *(next - 1);
  const double s = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  spline::Pose d;
  d.q_w_b = a.delta.q_w_b.slerp(s, b.delta.q_w_b).normalized();
  d.p_w_b = (1.0 - s) * a.delta.p_w_b + s * b.delta.p_w_b;
  return d;
}

void ApplyInitialGuess(spline::CubicTrajectory* traj, int64_t first_knot, int64_t last_knot,
                       const std::vector<LocatedTarget>& targets) {
  for (int64_t k = first_knot; k <= last_knot; ++k) {
    const int64_t t_centre = traj->KnotTimeNs(k) - traj->DtNs() * (kN - 2) / 2;
    const spline::Pose d = CorrectionAt(targets, t_centre);
    Eigen::Quaterniond& q = traj->RotationKnot(k);
    Eigen::Vector3d& p = traj->PositionKnot(k);
    q = (d.q_w_b * q).normalized();
    p = d.q_w_b * p + d.p_w_b;
  }
}

/// The original spline's body rate and body-frame velocity at one sample.
struct ShapeSample {
  spline::SegmentPosition sp;
  Eigen::Vector3d w_b;
  Eigen::Vector3d v_b;
};

std::vector<ShapeSample> SampleShape(const spline::CubicTrajectory& traj, SegmentRange range, int per_segment) {
  std::vector<ShapeSample> out;
  for (int64_t s = range.first; s <= range.last; ++s) {
    for (int i = 0; i < per_segment; ++i) {
      const spline::SegmentPosition sp{s, (i + 0.5) / per_segment};
      const spline::So3Segment<kN> rot = traj.RotationSegment(sp);
      const Eigen::Quaterniond R = rot.Rotation();
      const Eigen::Vector3d v = traj.PositionSegment(sp).Velocity();
      out.push_back({sp, rot.AngularVelocity(), R.conjugate() * v});
    }
  }
  return out;
}

/// Pointers of the 4 rotation knots then the 4 position knots of a segment.
void AddResiduals(spline::CubicTrajectory* traj, const std::vector<LocatedTarget>& targets,
                  const std::vector<ShapeSample>& samples, const SplineCorrectionOptions& o, ceres::Problem* problem) {
  const double inv_dt = 1.0 / traj->Dt();
  // Densities to per-sample sigmas: each sample stands for dt / n seconds.
  const double sqrt_span = std::sqrt(traj->Dt() / std::max(1, o.samples_per_segment));
  const double sigma_w = o.angular_velocity_sigma / sqrt_span, sigma_v = o.velocity_sigma / sqrt_span;
  factor::Matrix6d sqrt_info = factor::Matrix6d::Zero();
  sqrt_info.diagonal() << Eigen::Vector3d::Constant(1.0 / o.rotation_sigma), Eigen::Vector3d::Constant(1.0 / o.position_sigma);
  for (const LocatedTarget& t : targets) {
    problem->AddResidualBlock(new factor::AbsolutePoseFactor(t.pose.q_w_b, t.pose.p_w_b, t.sp.u, inv_dt, sqrt_info), nullptr,
                              factor::AbsolutePoseFactor::Blocks(*traj, t.sp.segment));
  }
  for (const ShapeSample& s : samples) {
    problem->AddResidualBlock(new factor::AngularVelocityFactor(s.w_b, s.sp.u, inv_dt, sigma_w), nullptr,
                              factor::AngularVelocityFactor::Blocks(*traj, s.sp.segment));
    problem->AddResidualBlock(new factor::BodyVelocityFactor(s.v_b, s.sp.u, inv_dt, sigma_v), nullptr,
                              factor::BodyVelocityFactor::Blocks(*traj, s.sp.segment));
  }
}

/// Largest rotation / position distance of the spline from the targets.
void TargetErrors(const spline::CubicTrajectory& traj, const std::vector<LocatedTarget>& targets,
                  SplineCorrectionSummary* s) {
  for (const LocatedTarget& t : targets) {
    const Eigen::Quaterniond q = traj.RotationSegment(t.sp).Rotation();
    const Eigen::Vector3d p = traj.PositionSegment(t.sp).Position();
    s->max_rotation_error_rad = std::max(s->max_rotation_error_rad, so3::Minus(q, t.pose.q_w_b).norm());
    s->max_position_error_m = std::max(s->max_position_error_m, (p - t.pose.p_w_b).norm());
  }
}

}  // namespace

bool CorrectSpline(spline::CubicTrajectory* traj, int64_t first_knot, int64_t last_knot,
                   const std::vector<TimedCorrectedPose>& targets, const SplineCorrectionOptions& options,
                   SplineCorrectionSummary* summary) {
  SplineCorrectionSummary local;
  SplineCorrectionSummary& out = summary ? *summary : local;
  out = SplineCorrectionSummary();
  const int64_t num_knots = static_cast<int64_t>(traj->NumKnots());
  if (first_knot < 0 || first_knot > last_knot || last_knot >= num_knots || last_knot < kN - 1) {
    out.message = "knot range [" + std::to_string(first_knot) + ", " + std::to_string(last_knot) +
                   "] invalid for a spline of " + std::to_string(num_knots) + " knots";
    return false;
  }
  const SegmentRange range{std::max<int64_t>(0, first_knot - (kN - 1)), last_knot - (kN - 1)};
  const std::vector<LocatedTarget> located = LocateTargets(*traj, range, targets);
  out.num_targets = static_cast<int>(located.size());
  out.num_targets_skipped = static_cast<int>(targets.size() - located.size());
  out.num_knots = static_cast<int>(last_knot - first_knot + 1);
  if (located.empty()) {
    out.message = "no corrected pose in the time range of the knots to correct";
    return false;
  }
  const std::vector<ShapeSample> samples = SampleShape(*traj, range, std::max(1, options.samples_per_segment));
  out.num_samples = static_cast<int>(samples.size());

  // A copy of the knots in range, restored if the solve fails.
  std::vector<spline::Pose> saved;
  for (int64_t k = first_knot; k <= last_knot; ++k) saved.push_back({traj->RotationKnot(k), traj->PositionKnot(k)});
  if (options.initialize) ApplyInitialGuess(traj, first_knot, last_knot, located);

  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  AddResiduals(traj, located, samples, options, &problem);
  So3Manifold so3;
  for (int64_t k = range.first; k <= last_knot; ++k) {
    double* q = traj->RotationKnot(k).coeffs().data();
    double* p = traj->PositionKnot(k).data();
    if (problem.HasParameterBlock(q)) problem.SetManifold(q, &so3);
    if (k >= first_knot) continue;
    for (double* block : {q, p}) {
      if (problem.HasParameterBlock(block)) problem.SetParameterBlockConstant(block);
    }
  }

  // The banded problem (each residual on 4 consecutive knots, up to thousands of knots).
  if (!SolveSparseLm(&problem, options.max_iterations, options.function_tolerance, options.threads, &out)) {
    for (int64_t k = first_knot; k <= last_knot; ++k) {
      traj->RotationKnot(k) = saved[static_cast<size_t>(k - first_knot)].q_w_b;
      traj->PositionKnot(k) = saved[static_cast<size_t>(k - first_knot)].p_w_b;
    }
    return false;
  }
  for (int64_t k = first_knot; k <= last_knot; ++k) traj->RotationKnot(k).normalize();
  TargetErrors(*traj, located, &out);
  return true;
}

}  // namespace clic::loop
