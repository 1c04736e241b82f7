#include "clic/factor/pose_factors.h"

#include <gtest/gtest.h>

#include "clic/spline/trajectory.h"
#include "support/factor_check.h"
#include "support/random_state.h"

namespace clic::factor {
namespace {

using test::RotationCase;
constexpr double kInvDt = 1.0 / 0.03;

Matrix6d RandomSqrtInfo(std::mt19937& rng) {
  Matrix6d L = Matrix6d::Identity() * 5.0;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < i; ++j) L(i, j) = 0.3 * test::RandomVector(rng).x();
  }
  return L;
}

TEST(VelocityFactor, ResidualAndJacobians) {
  std::mt19937 rng(111);
  test::Knots k = test::RandomKnots(rng, 4, RotationCase::kRandom);
  spline::CubicTrajectory traj(30000000, 0);
  for (int i = 0; i < 4; ++i) traj.PushKnot(k.q[i], k.p[i]);
  const Eigen::Vector3d v = *traj.Velocity(9000000);  // u = 0.3
  const VelocityFactor exact(v, 0.3, kInvDt, 0.1);
  const std::vector<double*> segment = k.Segment(0);
  std::vector<double*> params(segment.begin() + 4, segment.end());  // the position knots
  EXPECT_LT(test::EvaluateResiduals(exact, params).norm(), 1e-9);
  for (double u : test::HardUs()) {
    const VelocityFactor f(test::RandomVector(rng), u, kInvDt, 0.1);
    EXPECT_LT(test::CheckJacobians(f, params, {}).max_error, 1e-6) << "u=" << u;
  }
}

TEST(AbsolutePoseFactor, ResidualAndJacobians) {
  std::mt19937 rng(112);
  for (RotationCase c : {RotationCase::kRandom, RotationCase::kZero, RotationCase::kNearPi}) {
    for (double u : test::HardUs()) {
      test::Knots k = test::RandomKnots(rng, 4, c);
      const Eigen::Quaterniond q_m = so3::Plus(k.q[1], test::RandomVector(rng, 0.5));
      const AbsolutePoseFactor f(q_m, test::RandomVector(rng), u, kInvDt, RandomSqrtInfo(rng));
      const auto params = k.Segment(0);
      const auto check = test::CheckJacobians(f, params, std::set<const double*>(params.begin(), params.begin() + 4));
      EXPECT_LT(check.max_error, 1e-6) << test::Name(c) << " u=" << u << "\n" << check.report;
    }
  }
  // At the measured pose the residual is zero.
  test::Knots k = test::RandomKnots(rng, 4, RotationCase::kRandom);
  spline::CubicTrajectory traj(30000000, 0);
  for (int i = 0; i < 4; ++i) traj.PushKnot(k.q[i], k.p[i]);
  const auto pose = *traj.PoseAt(21000000);
  const AbsolutePoseFactor exact(pose.q_w_b, pose.p_w_b, 0.7, kInvDt, Matrix6d::Identity());
  EXPECT_LT(test::EvaluateResiduals(exact, k.Segment(0)).norm(), 1e-9);
}

TEST(RelativePoseFactor, ResidualAndJacobiansForSharedAndSeparateKnots) {
  std::mt19937 rng(113);
  for (RotationCase c : {RotationCase::kRandom, RotationCase::kZero, RotationCase::kNearPi}) {
    for (const auto& [sa, sb] : std::vector<std::pair<int, int>>{{2, 2}, {1, 3}, {0, 6}}) {
      test::Knots k = test::RandomKnots(rng, 10, c);
      const RelativePoseFactor f(sa, 0.25, sb, 0.8, kInvDt, test::RandomRotation(rng), test::RandomVector(rng),
                                 RandomSqrtInfo(rng));
      std::vector<double*> params;
      for (int64_t knot : f.Knots()) params.push_back(k.q[knot].coeffs().data());
      for (int64_t knot : f.Knots()) params.push_back(k.p[knot].data());
      const auto check = test::CheckJacobians(f, params, std::set<const double*>(params.begin(), params.begin() + f.Knots().size()));
      EXPECT_LT(check.max_error, 1e-6) << test::Name(c) << " segments " << sa << "," << sb << "\n" << check.report;
    }
  }
  // The measured relative pose of the spline itself gives zero.
  test::Knots k = test::RandomKnots(rng, 10, RotationCase::kRandom);
  spline::CubicTrajectory traj(30000000, 0);
  for (int i = 0; i < 10; ++i) traj.PushKnot(k.q[i], k.p[i]);
  const auto a = *traj.PoseAt(30000000 + 7500000), b = *traj.PoseAt(180000000 + 24000000);
  const RelativePoseFactor exact(1, 0.25, 6, 0.8, kInvDt, a.q_w_b.conjugate() * b.q_w_b,
                                 a.q_w_b.conjugate() * (b.p_w_b - a.p_w_b), Matrix6d::Identity());
  std::vector<double*> params;
  for (int64_t knot : exact.Knots()) params.push_back(k.q[knot].coeffs().data());
  for (int64_t knot : exact.Knots()) params.push_back(k.p[knot].data());
  EXPECT_LT(test::EvaluateResiduals(exact, params).norm(), 1e-9);
}

TEST(AngularVelocityFactor, ResidualAndJacobians) {
  std::mt19937 rng(114);
  for (RotationCase c : {RotationCase::kRandom, RotationCase::kZero, RotationCase::kNearPi}) {
    for (double u : test::HardUs()) {
      test::Knots k = test::RandomKnots(rng, 4, c);
      const AngularVelocityFactor f(test::RandomVector(rng), u, kInvDt, 0.02);
      const auto segment = k.Segment(0);
      const std::vector<double*> params(segment.begin(), segment.begin() + 4);  // the rotation knots
      const auto check = test::CheckJacobians(f, params, std::set<const double*>(params.begin(), params.end()));
      EXPECT_LT(check.max_error, 1e-6) << test::Name(c) << " u=" << u << "\n" << check.report;
    }
  }
  // The spline's own body rate gives zero.
  test::Knots k = test::RandomKnots(rng, 4, RotationCase::kRandom);
  spline::CubicTrajectory traj(30000000, 0);
  for (int i = 0; i < 4; ++i) traj.PushKnot(k.q[i], k.p[i]);
  const AngularVelocityFactor exact(*traj.AngularVelocity(12000000), 0.4, kInvDt, 0.02);
  const auto segment = k.Segment(0);
  EXPECT_LT(test::EvaluateResiduals(exact, std::vector<double*>(segment.begin(), segment.begin() + 4)).norm(), 1e-9);
}

TEST(BodyVelocityFactor, ResidualAndJacobians) {
  std::mt19937 rng(115);
  for (RotationCase c : {RotationCase::kRandom, RotationCase::kZero, RotationCase::kNearPi}) {
    for (double u : test::HardUs()) {
      test::Knots k = test::RandomKnots(rng, 4, c);
      const BodyVelocityFactor f(test::RandomVector(rng), u, kInvDt, 0.05);
      const auto params = k.Segment(0);
      const auto check = test::CheckJacobians(f, params, std::set<const double*>(params.begin(), params.begin() + 4));
      EXPECT_LT(check.max_error, 1e-6) << test::Name(c) << " u=" << u << "\n" << check.report;
    }
  }
  // R^T v of the spline itself gives zero.
  test::Knots k = test::RandomKnots(rng, 4, RotationCase::kRandom);
  spline::CubicTrajectory traj(30000000, 0);
  for (int i = 0; i < 4; ++i) traj.PushKnot(k.q[i], k.p[i]);
  const Eigen::Vector3d v_b = traj.Rotation(18000000)->conjugate() * *traj.Velocity(18000000);
  const BodyVelocityFactor exact(v_b, 0.6, kInvDt, 0.05);
  EXPECT_LT(test::EvaluateResiduals(exact, k.Segment(0)).norm(), 1e-9);
}

TEST(PoseGraphEdgeFactor, ResidualAndJacobians) {
  std::mt19937 rng(116);
  // Random poses; the same rotation at both ends (zero relative rotation); and a residual rotation
  // near pi, where Jr^-1 is largest.
  for (int trial = 0; trial < 12; ++trial) {
    Eigen::Quaterniond q_i = test::RandomRotation(rng), q_j = test::RandomRotation(rng), dq = test::RandomRotation(rng);
    if (trial % 3 == 1) {
      q_j = q_i;
      dq = Eigen::Quaterniond::Identity();
    }
    if (trial % 3 == 2) dq = (q_i.conjugate() * q_j * so3::Exp(test::RandomRotationVector(rng, M_PI - 1e-3))).normalized();
    Eigen::Vector3d p_i = test::RandomVector(rng, 3.0), p_j = test::RandomVector(rng, 3.0);
    const PoseGraphEdgeFactor f(dq, test::RandomVector(rng), RandomSqrtInfo(rng));
    std::vector<double*> params{q_i.coeffs().data(), p_i.data(), q_j.coeffs().data(), p_j.data()};
    const auto check = test::CheckJacobians(f, params, {q_i.coeffs().data(), q_j.coeffs().data()});
    EXPECT_LT(check.max_error, 1e-6) << "trial " << trial << "\n" << check.report;
  }
  // The relative pose of the two poses themselves gives zero.
  Eigen::Quaterniond q_i = test::RandomRotation(rng), q_j = test::RandomRotation(rng);
  Eigen::Vector3d p_i = test::RandomVector(rng), p_j = test::RandomVector(rng);
  const PoseGraphEdgeFactor exact(q_i.conjugate() * q_j, q_i.conjugate() * (p_j - p_i), RandomSqrtInfo(rng));
  EXPECT_LT(test::EvaluateResiduals(exact, {q_i.coeffs().data(), p_i.data(), q_j.coeffs().data(), p_j.data()}).norm(), 1e-9);
}

}  // namespace
}  // namespace clic::factor
