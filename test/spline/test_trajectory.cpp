#include "clic/spline/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>

#include "support/numeric.h"

namespace clic::spline {
namespace {

constexpr int64_t kDtNs = 30000000;  // 0.03 s
constexpr int64_t kStartNs = 1600000000LL * kNsPerSec + 123456789;  // a Unix-time start

CubicTrajectory RandomTrajectory(std::mt19937& rng, int num_knots) {
  CubicTrajectory traj(kDtNs, kStartNs);
  Eigen::Quaterniond q = test::RandomRotation(rng);
  Eigen::Vector3d p = test::RandomVector(rng);
  for (int i = 0; i < num_knots; ++i) {
    traj.PushKnot(q, p);
    q = so3::Plus(q, test::RandomVector(rng, 0.3));
    p += test::RandomVector(rng, 0.1);
  }
  return traj;
}

TEST(Trajectory, ValidRangeAndOutOfRangeQueries) {
  std::mt19937 rng(51);
  CubicTrajectory traj(kDtNs, kStartNs);
  EXPECT_FALSE(traj.Valid());
  EXPECT_FALSE(traj.Rotation(kStartNs).has_value());  // no knots: nothing to read
  for (int i = 0; i < 3; ++i) traj.PushKnot(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero());
  EXPECT_FALSE(traj.Position(kStartNs).has_value());  // 3 < N knots
  traj = RandomTrajectory(rng, 10);
  EXPECT_TRUE(traj.Valid());
  EXPECT_EQ(traj.MinTimeNs(), kStartNs);
  EXPECT_EQ(traj.MaxTimeNs(), kStartNs + 7 * kDtNs);  // K - N + 1 = 7 segments
  EXPECT_TRUE(traj.Rotation(traj.MinTimeNs()).has_value());
  EXPECT_TRUE(traj.Rotation(traj.MaxTimeNs()).has_value());
  EXPECT_FALSE(traj.Rotation(traj.MinTimeNs() - 1).has_value());
  EXPECT_FALSE(traj.Rotation(traj.MaxTimeNs() + 1).has_value());
  EXPECT_FALSE(traj.Velocity(traj.MaxTimeNs() + kDtNs).has_value());
  EXPECT_FALSE(traj.AngularAcceleration(0).has_value());
  EXPECT_FALSE(traj.Locate(traj.MaxTimeNs(), 1e-9).has_value());      // offset pushes it out
  EXPECT_FALSE(traj.Locate(traj.MinTimeNs(), std::nan("")).has_value());
  EXPECT_TRUE(traj.Locate(traj.MaxTimeNs(), -1e-9).has_value());
}

TEST(Trajectory, LocateAndControlPointRange) {
  std::mt19937 rng(52);
  const CubicTrajectory traj = RandomTrajectory(rng, 10);
  const auto sp = traj.Locate(kStartNs + 2 * kDtNs + kDtNs / 4);
  ASSERT_TRUE(sp);
  EXPECT_EQ(sp->segment, 2);
  EXPECT_DOUBLE_EQ(sp->u, 0.25);
  const auto range = traj.ControlPointRange(kStartNs + 2 * kDtNs + kDtNs / 4);
  ASSERT_TRUE(range);
  EXPECT_EQ(range->first, 2);
  EXPECT_EQ(range->second, 5);
  // The end of the range belongs to the last segment with u = 1.
  const auto end = traj.Locate(traj.MaxTimeNs());
  EXPECT_EQ(end->segment, 6);
  EXPECT_DOUBLE_EQ(end->u, 1.0);
  // A sub-nanosecond offset moves u by that fraction: time offsets keep their resolution.
  const auto a = traj.Locate(kStartNs + kDtNs, 0.0);
  const auto b = traj.Locate(kStartNs + kDtNs, 0.25e-9);
  EXPECT_NEAR(b->u - a->u, 0.25 / static_cast<double>(kDtNs), 1e-15);
}

TEST(Trajectory, ExtendToPushesKnotsUntilTheTimeIsCovered) {
  CubicTrajectory traj(kDtNs, kStartNs);
  Pose start;
  start.p_w_b = Eigen::Vector3d(1, 2, 3);
  traj.ExtendTo(kStartNs + 5 * kDtNs + 1, start);
  EXPECT_GE(traj.MaxTimeNs(), kStartNs + 5 * kDtNs + 1);
  EXPECT_LT(traj.MaxTimeNs() - kDtNs, kStartNs + 5 * kDtNs + 1);
  EXPECT_EQ(traj.NumKnots(), 9u);  // K - N + 1 = 6 segments reach start + 6 dt
  EXPECT_LT((*traj.Position(kStartNs + 3 * kDtNs) - start.p_w_b).norm(), 1e-14);
  // Knot addresses stay valid while knots are pushed (Ceres holds them).
  const double* first = traj.RotationKnot(0).coeffs().data();
  traj.ExtendTo(kStartNs + 500 * kDtNs);
  EXPECT_EQ(first, traj.RotationKnot(0).coeffs().data());
}

TEST(Trajectory, ReproducesConstantVelocityAndConstantAngularVelocityExactly) {
  // Knots on a line with constant spacing and rotations with a constant body-frame increment are
  // represented exactly: p(t) = p0 + v t, R(t) = R0 Exp(w t) (cumulative weights sum to 1 + u).
  const Eigen::Vector3d v(1.5, -0.5, 0.25);
  const Eigen::Vector3d w(0.3, -1.2, 2.0);
  const Eigen::Quaterniond r0 = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 1, 0).normalized()));
  const double dt = 1e-9 * kDtNs;
  CubicTrajectory traj(kDtNs, kStartNs);
  // Knot i is centred at time KnotTime(i - 1) for a cubic spline.
  for (int i = 0; i < 20; ++i) {
    const double ti = (i - 1) * dt;
    traj.PushKnot(r0 * so3::Exp((w * ti).eval()), v * ti);
  }
  for (int64_t t = traj.MinTimeNs(); t <= traj.MaxTimeNs(); t += 7777777) {
    const double s = 1e-9 * static_cast<double>(t - kStartNs);
    EXPECT_LT((*traj.Position(t) - v * s).norm(), 1e-12);
    EXPECT_LT((*traj.Velocity(t) - v).norm(), 1e-11);
    EXPECT_LT(traj.Acceleration(t)->norm(), 1e-9);
    EXPECT_LT(traj.Jerk(t)->norm(), 1e-6);
    EXPECT_LT(so3::Minus(*traj.Rotation(t), Eigen::Quaterniond(r0 * so3::Exp((w * s).eval()))).norm(), 1e-12);
    EXPECT_LT((*traj.AngularVelocity(t) - w).norm(), 1e-10);
    EXPECT_LT(traj.AngularAcceleration(t)->norm(), 1e-8);
  }
}

TEST(Trajectory, IsC2ContinuousAcrossKnots) {
  std::mt19937 rng(53);
  const CubicTrajectory traj = RandomTrajectory(rng, 12);
  for (int s = 1; s < 8; ++s) {
    const int64_t t = kStartNs + s * kDtNs;
    // Evaluate the end of segment s-1 (u = 1) and the start of segment s (u = 0).
    const auto left = SegmentPosition{s - 1, 1.0}, right = SegmentPosition{s, 0.0};
    const auto rl = traj.RotationSegment(left), rr = traj.RotationSegment(right);
    const auto pl = traj.PositionSegment(left), pr = traj.PositionSegment(right);
    EXPECT_LT(so3::Minus(rl.Rotation(), rr.Rotation()).norm(), 1e-12) << t;
    EXPECT_LT((rl.AngularVelocity() - rr.AngularVelocity()).norm(), 1e-9);
    EXPECT_LT((rl.AngularAcceleration() - rr.AngularAcceleration()).norm(), 1e-7);
    for (int k = 0; k <= 2; ++k) EXPECT_LT((pl.Evaluate(k) - pr.Evaluate(k)).norm(), 1e-9) << "k " << k;
  }
}

TEST(Trajectory, QueryJacobiansThroughTheContainerMatchNumeric) {
  // Perturb the knots inside the container, at times right after and right before a knot time.
  std::mt19937 rng(54);
  CubicTrajectory traj = RandomTrajectory(rng, 10);
  for (int64_t t : {kStartNs + 3 * kDtNs, kStartNs + 3 * kDtNs + 1, kStartNs + 4 * kDtNs - 1,
                    kStartNs + 3 * kDtNs + kDtNs / 3, traj.MaxTimeNs()}) {
    CubicTrajectory::So3Jac jr, jw;
    CubicTrajectory::RdJac jp;
    const Eigen::Quaterniond r = *traj.Rotation(t, &jr);
    traj.AngularVelocity(t, &jw);
    traj.Velocity(t, &jp);
    EXPECT_EQ(jr.start_index, traj.ControlPointRange(t)->first);
    EXPECT_EQ(jp.start_index, jr.start_index);
    for (int m = 0; m < 4; ++m) {
      const int64_t idx = jr.start_index + m;
      const Eigen::Quaterniond saved = traj.RotationKnot(idx);
      const Eigen::Matrix3d num_r = test::NumericJacobian3<3>([&](const Eigen::Vector3d& d) -> Eigen::Vector3d {
        traj.RotationKnot(idx) = so3::Plus(saved, d);
        const Eigen::Vector3d out = so3::Minus(*traj.Rotation(t), r);
        traj.RotationKnot(idx) = saved;
        return out;
      });
      const Eigen::Matrix3d num_w = test::NumericJacobian3<3>([&](const Eigen::Vector3d& d) -> Eigen::Vector3d {
        traj.RotationKnot(idx) = so3::Plus(saved, d);
        const Eigen::Vector3d out = *traj.AngularVelocity(t);
        traj.RotationKnot(idx) = saved;
        return out;
      });
      const Eigen::Vector3d p_saved = traj.PositionKnot(idx);
      const Eigen::Matrix3d num_v = test::NumericJacobian3<3>([&](const Eigen::Vector3d& d) -> Eigen::Vector3d {
        traj.PositionKnot(idx) = p_saved + d;
        const Eigen::Vector3d out = *traj.Velocity(t);
        traj.PositionKnot(idx) = p_saved;
        return out;
      });
      EXPECT_LT(test::RelativeError(jr.d_knot[m], num_r), 1e-6) << "t " << t << " knot " << m;
      EXPECT_LT(test::RelativeError(jw.d_knot[m], num_w), 1e-6) << "t " << t << " knot " << m;
      EXPECT_LT(test::RelativeError((jp.weight[m] * Eigen::Matrix3d::Identity()).eval(), num_v), 1e-6);
    }
  }
}

TEST(Trajectory, PoseAtAgreesWithSeparateQueries) {
  std::mt19937 rng(55);
  const CubicTrajectory traj = RandomTrajectory(rng, 8);
  const int64_t t = kStartNs + 2 * kDtNs + 12345;
  const auto pose = traj.PoseAt(t);
  ASSERT_TRUE(pose);
  EXPECT_LT(so3::Minus(pose->q_w_b, *traj.Rotation(t)).norm(), 1e-15);
  EXPECT_LT((pose->p_w_b - *traj.Position(t)).norm(), 1e-15);
  EXPECT_FALSE(traj.PoseAt(traj.MaxTimeNs() + 1).has_value());
}

#if CLIC_ASSERTS_ENABLED
TEST(TrajectoryDeathTest, KnotAccessOutOfRangeAsserts) {
  std::mt19937 rng(56);
  const CubicTrajectory traj = RandomTrajectory(rng, 5);
  EXPECT_DEATH(traj.RotationKnot(5), "knot index out of range");
  EXPECT_DEATH(traj.PositionKnot(-1), "knot index out of range");
}
#endif

}  // namespace
}  // namespace clic::spline
