#include "clic/factor/lidar_factor.h"

#include <gtest/gtest.h>

#include "clic/spline/trajectory.h"
#include "support/factor_check.h"
#include "support/random_state.h"

namespace clic::factor {
namespace {

using test::RotationCase;
constexpr double kInvDt = 1.0 / 0.03;

TEST(LidarPlaneFactor, JacobiansMatchNumericAtRandomAndHardStates) {
  std::mt19937 rng(81);
  for (RotationCase c : {RotationCase::kRandom, RotationCase::kZero, RotationCase::kNearPi}) {
    for (double u : test::HardUs()) {
      test::Knots k = test::RandomKnots(rng, 4, c);
      Eigen::Quaterniond q_il = c == RotationCase::kZero ? Eigen::Quaterniond::Identity() : test::RandomRotation(rng);
      Eigen::Vector3d t_il = test::RandomVector(rng, 0.3);
      const Eigen::Vector3d p_l = test::RandomVector(rng, 10.0);
      const Eigen::Vector3d n = test::RandomVector(rng).normalized();
      const LidarPlaneFactor f(p_l, n, 1.7, u, kInvDt, 0.05);
      std::vector<double*> params = k.Segment(0);
      params.push_back(q_il.coeffs().data());
      params.push_back(t_il.data());
      std::set<const double*> quats(params.begin(), params.begin() + 4);
      quats.insert(q_il.coeffs().data());
      const auto check = test::CheckJacobians(f, params, quats);
      EXPECT_LT(check.max_error, 1e-6) << test::Name(c) << " u=" << u << "\n" << check.report;
    }
  }
}

TEST(LidarPlaneFactor, ResidualIsTheWeightedPointToPlaneDistance) {
  std::mt19937 rng(82);
  test::Knots k = test::RandomKnots(rng, 4, RotationCase::kRandom);
  Eigen::Quaterniond q_il = test::RandomRotation(rng);
  Eigen::Vector3d t_il(-0.05, 0.0, 0.055);
  // The point's world position from the spline, computed independently with the trajectory class.
  spline::CubicTrajectory traj(30000000, 0);
  for (int i = 0; i < 4; ++i) traj.PushKnot(k.q[i], k.p[i]);
  const int64_t t_ns = 12000000;  // u = 0.4
  const auto pose = *traj.PoseAt(t_ns);
  const Eigen::Vector3d p_l(4.0, -2.0, 1.0);
  const Eigen::Vector3d p_w = pose.q_w_b * (q_il * p_l + t_il) + pose.p_w_b;
  const Eigen::Vector3d n = Eigen::Vector3d(1, 2, 2).normalized();
  const double sigma = 0.02;
  for (double offset : {0.0, 0.1, -0.25}) {
    const double d = -n.dot(p_w) + offset;  // the plane lies `offset` behind the point along n
    const LidarPlaneFactor f(p_l, n, d, 0.4, kInvDt, sigma);
    std::vector<double*> params = k.Segment(0);
    params.push_back(q_il.coeffs().data());
    params.push_back(t_il.data());
    EXPECT_NEAR(test::EvaluateResiduals(f, params)[0], offset / sigma, 1e-9);
  }
}

std::vector<LidarSegmentFactor::Point> RandomPoints(std::mt19937& rng, int n) {
  std::vector<LidarSegmentFactor::Point> points;
  const std::vector<double> us = test::HardUs();
  for (int i = 0; i < n; ++i) {
    points.push_back({test::RandomVector(rng, 10.0), test::RandomVector(rng).normalized(), 2.0 * test::RandomVector(rng).x(),
                      us[i % us.size()]});
  }
  return points;
}

TEST(LidarSegmentFactor, JacobiansMatchNumericWithAndWithoutTheLoss) {
  std::mt19937 rng(83);
  for (RotationCase c : {RotationCase::kRandom, RotationCase::kZero, RotationCase::kNearPi}) {
    for (const char* loss : {"none", "huber", "cauchy"}) {
      test::Knots k = test::RandomKnots(rng, 4, c);
      Eigen::Quaterniond q_il = test::RandomRotation(rng);
      Eigen::Vector3d t_il = test::RandomVector(rng, 0.3);
      const LidarSegmentFactor f(RandomPoints(rng, 9), kInvDt, 0.05, {loss, 3.0});
      std::vector<double*> params = k.Segment(0);
      params.push_back(q_il.coeffs().data());
      params.push_back(t_il.data());
      std::set<const double*> quats(params.begin(), params.begin() + 4);
      quats.insert(q_il.coeffs().data());
      const auto check = test::CheckJacobians(f, params, quats);
      EXPECT_LT(check.max_error, 1e-6) << test::Name(c) << " loss " << loss << "\n" << check.report;
    }
  }
}

TEST(LidarSegmentFactor, EqualsThePerPointFactorsAndFoldsTheRobustCostExactly) {
  std::mt19937 rng(84);
  test::Knots k = test::RandomKnots(rng, 4, RotationCase::kRandom);
  Eigen::Quaterniond q_il = test::RandomRotation(rng);
  Eigen::Vector3d t_il = test::RandomVector(rng, 0.3);
  std::vector<double*> params = k.Segment(0);
  params.push_back(q_il.coeffs().data());
  params.push_back(t_il.data());
  const auto points = RandomPoints(rng, 12);
  const LidarSegmentFactor plain(points, kInvDt, 0.05, {"none", 1.0});
  const LidarSegmentFactor robust(points, kInvDt, 0.05, {"huber", 3.0});
  const Eigen::VectorXd r_plain = test::EvaluateResiduals(plain, params);
  const Eigen::VectorXd r_robust = test::EvaluateResiduals(robust, params);
  ceres::HuberLoss huber(3.0);
  double robust_cost = 0.0;
  for (size_t i = 0; i < points.size(); ++i) {
    const LidarPlaneFactor single(points[i].p_l, points[i].normal_w, points[i].d_w, points[i].u, kInvDt, 0.05);
    EXPECT_NEAR(test::EvaluateResiduals(single, params)[0], r_plain[i], 1e-12);
    double rho[3];
    huber.Evaluate(r_plain[i] * r_plain[i], rho);
    robust_cost += rho[0];
  }
  EXPECT_NEAR(r_robust.squaredNorm(), robust_cost, 1e-9 * robust_cost);
  EXPECT_GT(r_plain.squaredNorm(), robust_cost);  // some points are outliers at 3 sigma
}

}  // namespace
}  // namespace clic::factor
