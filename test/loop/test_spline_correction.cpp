#include "clic/loop/spline_correction.h"

#include <gtest/gtest.h>

#include <cmath>

#include "support/numeric.h"

namespace clic::loop {
namespace {

using spline::CubicTrajectory;
using spline::Pose;

constexpr int64_t kDtNs = 30000000;  // 0.03 s, the paper's knot spacing
constexpr int64_t kStartNs = 1600000000LL * kNsPerSec;
constexpr double kDuration = 40.0;   // s
constexpr double kDriftStart = 4.0;  // s after the start: no drift before

/// A smooth motion with a slow loop and faster wiggles (up to ~0.4 Hz), of the size of a vehicle
/// or handheld run: positions within 10 m, rates up to ~0.6 rad/s.
Pose Motion(double t) {
  Pose pose;
  pose.p_w_b = Eigen::Vector3d(8.0 * std::cos(0.3 * t) + 0.5 * std::sin(2.1 * t),
                               6.0 * std::sin(0.3 * t) + 0.3 * std::cos(1.7 * t), 1.0 + 0.4 * std::sin(0.9 * t));
  pose.q_w_b = so3::Exp(Eigen::Vector3d(0.0, 0.0, 0.3 * t + 0.2 * std::sin(1.3 * t))) *
               so3::Exp(Eigen::Vector3d(0.0, 0.1 * std::sin(2.3 * t), 0.0)) *
               so3::Exp(Eigen::Vector3d(0.15 * std::sin(1.9 * t), 0.0, 0.0));
  return pose;
}

/// A rigid drift of the world that grows linearly after kDriftStart: 0.36 rad of (mostly) yaw and
/// 4 m of translation at the end.
Pose Drift(double t) {
  const double s = std::max(0.0, t - kDriftStart);
  return {so3::Exp(Eigen::Vector3d(0.002, -0.003, 0.01) * s), Eigen::Vector3d(0.1, -0.05, 0.02) * s};
}

/// Time (s since the start) of knot k's centre: its cubic basis function peaks one spacing before
/// its knot time.
double KnotCentre(int64_t k) { return static_cast<double>((k - 1) * kDtNs) * 1e-9; }

CubicTrajectory Truth() {
  CubicTrajectory traj(kDtNs, kStartNs);
  const int64_t num_knots = static_cast<int64_t>(kDuration * 1e9 / kDtNs) + 3;
  for (int64_t k = 0; k < num_knots; ++k) {
    const Pose pose = Motion(KnotCentre(k));
    traj.PushKnot(pose.q_w_b, pose.p_w_b);
  }
  return traj;
}

/// The truth with every knot moved by the drift at its centre time.
CubicTrajectory Drifted(const CubicTrajectory& truth) {
  CubicTrajectory traj(kDtNs, kStartNs);
  for (int64_t k = 0; k < static_cast<int64_t>(truth.NumKnots()); ++k) {
    const Pose d = Drift(KnotCentre(k));
    traj.PushKnot(d.q_w_b * truth.RotationKnot(k), d.q_w_b * truth.PositionKnot(k) + d.p_w_b);
  }
  return traj;
}

/// The truth as an odometry drifts: from kDriftStart on, each knot step is rotated by the drift's
/// rotation so far and scaled by 1 + scale_error (the body-frame velocity keeps its shape up to
/// the scale, the world-frame path bends away).
CubicTrajectory OdometryDrifted(const CubicTrajectory& truth, double scale_error) {
  CubicTrajectory traj(kDtNs, kStartNs);
  Eigen::Vector3d p = truth.PositionKnot(0);
  for (int64_t k = 0; k < static_cast<int64_t>(truth.NumKnots()); ++k) {
    const double t = KnotCentre(k);
    const Eigen::Quaterniond R_d = Drift(t).q_w_b;
    if (k > 0) {
      const double scale = t > kDriftStart ? 1.0 + scale_error : 1.0;
      p += scale * (R_d * (truth.PositionKnot(k) - truth.PositionKnot(k - 1)));
    }
    traj.PushKnot(R_d * truth.RotationKnot(k), p);
  }
  return traj;
}

struct Errors {
  double rotation_rad = 0.0;    ///< max
  double position_m = 0.0;      ///< max
  double velocity_mps = 0.0;    ///< max, world frame
  double rate_radps = 0.0;      ///< max, body rate
};

/// Largest differences of a against b over [t0, t1], every 5 ms.
Errors Compare(const CubicTrajectory& a, const CubicTrajectory& b, int64_t t0, int64_t t1) {
  Errors e;
  for (int64_t t = t0; t <= t1; t += 5000000) {
    const Pose pa = *a.PoseAt(t), pb = *b.PoseAt(t);
    e.rotation_rad = std::max(e.rotation_rad, so3::Minus(pa.q_w_b, pb.q_w_b).norm());
    e.position_m = std::max(e.position_m, (pa.p_w_b - pb.p_w_b).norm());
    e.velocity_mps = std::max(e.velocity_mps, (*a.Velocity(t) - *b.Velocity(t)).norm());
    e.rate_radps = std::max(e.rate_radps, (*a.AngularVelocity(t) - *b.AngularVelocity(t)).norm());
  }
  return e;
}

struct Scenario {
  CubicTrajectory truth = Truth();
  CubicTrajectory drifted = Drifted(truth);
  int64_t first_knot = static_cast<int64_t>(kDriftStart * 1e9 / kDtNs) + 1;  // centre at kDriftStart
  int64_t last_knot = static_cast<int64_t>(truth.NumKnots()) - 11;          // 10 knots after it
  /// The residuals' time range: segments first - 3 .. last - 3.
  int64_t t_begin = truth.KnotTimeNs(first_knot - 3);
  int64_t t_end = truth.KnotTimeNs(last_knot - 2);

  /// Truth poses every second from the first corrected knot's time, and one at t_end (the loop's
  /// end, the current keyscan; on the boundary, u = 1 of the last segment).
  std::vector<TimedCorrectedPose> Targets() const {
    std::vector<TimedCorrectedPose> targets;
    for (int64_t t = truth.KnotTimeNs(first_knot); t < t_end; t += kNsPerSec) targets.push_back({t, *truth.PoseAt(t)});
    targets.push_back({t_end, *truth.PoseAt(t_end)});
    return targets;
  }
};

/// Knots outside [first, last] are those of `before`, bit for bit.
void ExpectOutsideUnchanged(const CubicTrajectory& after, const CubicTrajectory& before, int64_t first, int64_t last) {
  for (int64_t k = 0; k < static_cast<int64_t>(after.NumKnots()); ++k) {
    if (k >= first && k <= last) continue;
    EXPECT_EQ(after.RotationKnot(k).coeffs(), before.RotationKnot(k).coeffs()) << k;
    EXPECT_EQ(after.PositionKnot(k), before.PositionKnot(k)) << k;
  }
}

TEST(SplineCorrection, RemovesAGrowingRigidDriftAndKeepsTheShape) {
  Scenario sc;
  CubicTrajectory traj = sc.drifted;
  const Errors before = Compare(traj, sc.truth, sc.t_begin, sc.t_end);
  SplineCorrectionSummary summary;
  ASSERT_TRUE(CorrectSpline(&traj, sc.first_knot, sc.last_knot, sc.Targets(), SplineCorrectionOptions(), &summary))
      << summary.message;
  const Errors after = Compare(traj, sc.truth, sc.t_begin, sc.t_end);
  // Measured (max over the 36 s of residuals, 5 ms steps), before -> after: rotation 0.379 ->
  // 1.3e-4 rad, position 5.61 m -> 4.3 mm, world velocity 1.14 -> 0.022 m/s, body rate 0.0106 ->
  // 0.0043 rad/s. The rate and velocity maxima sit at the drift's onset, where its rate jumps from
  // zero (elsewhere 4e-4 rad/s and 0.015 m/s): the drifted shape that the solve keeps differs from
  // the truth by the drift's rate. 37 targets, 3576 samples, 1192 knots, 3-4 iterations. (The
  // interpolated initial guess alone, which inverts exactly this kind of drift: 0.9 mm, 0.058 m/s,
  // 0.0053 rad/s.)
  EXPECT_GT(before.rotation_rad, 0.35);
  EXPECT_GT(before.position_m, 5.0);
  EXPECT_LT(after.rotation_rad, 3e-4);
  EXPECT_LT(after.position_m, 0.007);
  EXPECT_LT(after.velocity_mps, 0.035);
  EXPECT_LT(after.rate_radps, 0.007);
  EXPECT_EQ(summary.num_targets, 37);  // all, the one on the range's end too
  EXPECT_EQ(summary.num_targets_skipped, 0);
  EXPECT_EQ(summary.num_knots, static_cast<int>(sc.last_knot - sc.first_knot + 1));
  EXPECT_EQ(summary.num_samples, 3 * summary.num_knots);  // segments first - 3 .. last - 3
  EXPECT_TRUE(summary.converged) << summary.message;
  // The spline meets the corrected poses (measured 1.1e-4 rad, 3e-6 m).
  EXPECT_LT(summary.max_rotation_error_rad, 3e-4);
  EXPECT_LT(summary.max_position_error_m, 1e-4);
  ExpectOutsideUnchanged(traj, sc.drifted, sc.first_knot, sc.last_knot);
}

TEST(SplineCorrection, ConvergesWithoutTheInitialGuess) {
  // The solve alone, from the drifted knots (metres off): the same optimum.
  Scenario sc;
  CubicTrajectory guided = sc.drifted, unguided = sc.drifted;
  SplineCorrectionOptions o;
  ASSERT_TRUE(CorrectSpline(&guided, sc.first_knot, sc.last_knot, sc.Targets(), o, nullptr));
  o.initialize = false;
  SplineCorrectionSummary summary;
  ASSERT_TRUE(CorrectSpline(&unguided, sc.first_knot, sc.last_knot, sc.Targets(), o, &summary)) << summary.message;
  // Measured: cost 1.7e8 -> 28.8 in 5 iterations; the splines agree to 8e-8 m and 1e-11 rad.
  EXPECT_TRUE(summary.converged) << summary.message;
  const Errors diff = Compare(unguided, guided, sc.t_begin, sc.t_end);
  EXPECT_LT(diff.position_m, 1e-6);
  EXPECT_LT(diff.rotation_rad, 1e-6);
}

TEST(SplineCorrection, RemovesAnOdometryLikeDrift) {
  // Each knot step rotated by the drift so far and 1 % too long: the path bends away instead of
  // being moved rigidly, so the interpolated correction is only a start.
  Scenario sc;
  const CubicTrajectory drifted = OdometryDrifted(sc.truth, 0.01);
  CubicTrajectory traj = drifted;
  const Errors before = Compare(traj, sc.truth, sc.t_begin, sc.t_end);
  SplineCorrectionSummary summary;
  ASSERT_TRUE(CorrectSpline(&traj, sc.first_knot, sc.last_knot, sc.Targets(), SplineCorrectionOptions(), &summary))
      << summary.message;
  const Errors after = Compare(traj, sc.truth, sc.t_begin, sc.t_end);
  // Measured, before -> after: rotation 0.379 -> 1.3e-4 rad, position 3.09 m -> 3.3 mm, velocity
  // 1.18 -> 0.015 m/s, body rate 0.0106 -> 0.0043 rad/s; 3 iterations. (The initial guess alone:
  // 4.5 mm, 0.019 m/s; what stays is the 1 % scale error of the kept body velocity.)
  EXPECT_GT(before.position_m, 3.0);
  EXPECT_LT(after.rotation_rad, 3e-4);
  EXPECT_LT(after.position_m, 0.005);
  EXPECT_LT(after.velocity_mps, 0.025);
  EXPECT_LT(after.rate_radps, 0.007);
  EXPECT_TRUE(summary.converged) << summary.message;
  ExpectOutsideUnchanged(traj, drifted, sc.first_knot, sc.last_knot);
}

TEST(SplineCorrection, RejectsBadRangesAndMissingTargetsAndLeavesTheSpline) {
  Scenario sc;
  CubicTrajectory traj = sc.drifted;
  SplineCorrectionSummary summary;
  const auto targets = sc.Targets();
  const int64_t n = static_cast<int64_t>(traj.NumKnots());
  EXPECT_FALSE(CorrectSpline(&traj, -1, 10, targets, {}, &summary));
  EXPECT_FALSE(CorrectSpline(&traj, 20, 10, targets, {}, &summary));
  EXPECT_FALSE(CorrectSpline(&traj, 0, n, targets, {}, &summary));
  EXPECT_FALSE(CorrectSpline(&traj, 0, 2, targets, {}, &summary));
  EXPECT_NE(summary.message.find("invalid"), std::string::npos) << summary.message;
  // Targets only after the residuals' time range (their segments reach past last_knot).
  EXPECT_FALSE(CorrectSpline(&traj, 10, 100, {{traj.KnotTimeNs(200), *sc.truth.PoseAt(traj.KnotTimeNs(200))}}, {}, &summary));
  EXPECT_EQ(summary.num_targets_skipped, 1);
  for (int64_t k = 0; k < n; ++k) EXPECT_EQ(traj.PositionKnot(k), sc.drifted.PositionKnot(k)) << k;
}

}  // namespace
}  // namespace clic::loop
