#include "clic/spline/fit.h"

#include <gtest/gtest.h>

#include <cmath>

#include "support/numeric.h"

namespace clic::spline {
namespace {

constexpr int64_t kDtNs = 30000000;

TEST(FitTrajectory, RecoversASplineOfTheSameGrid) {
  // Samples at 200 Hz from a spline on the fitting grid: the fit is exact up to the solver.
  std::mt19937 rng(61);
  CubicTrajectory truth(kDtNs, 0);
  Eigen::Quaterniond q = test::RandomRotation(rng);
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < 40; ++i) {
    truth.PushKnot(q, p);
    q = so3::Plus(q, test::RandomVector(rng, 0.2));
    p += test::RandomVector(rng, 0.05);
  }
  std::vector<TimedPose> samples;
  for (int64_t t = truth.MinTimeNs(); t <= truth.MaxTimeNs(); t += 5000000) {
    const auto pose = truth.PoseAt(t);
    samples.push_back({t, pose->q_w_b, pose->p_w_b});
  }
  FitOptions options;
  options.dt_ns = kDtNs;
  options.regularization = 1e-12;
  FitReport report;
  const auto fit = FitTrajectory(samples, options, &report);
  ASSERT_TRUE(fit);
  EXPECT_EQ(fit->NumKnots(), truth.NumKnots());
  EXPECT_LT(report.max_position_m, 1e-8);
  EXPECT_LT(report.max_rotation_rad, 1e-8);
  for (int64_t i = 0; i < static_cast<int64_t>(truth.NumKnots()); ++i) {
    EXPECT_LT((fit->PositionKnot(i) - truth.PositionKnot(i)).norm(), 1e-6) << i;
    EXPECT_LT(so3::Minus(fit->RotationKnot(i), truth.RotationKnot(i)).norm(), 1e-6) << i;
  }
}

TEST(FitTrajectory, ApproximatesASmoothMotion) {
  // A 0.5 Hz helix with 1 rad/s yaw: the cubic spline at 0.03 s fits it to ~0.1 micrometre.
  std::vector<TimedPose> samples;
  for (int k = 0; k <= 1000; ++k) {
    const double t = k * 0.005;
    TimedPose s;
    s.t_ns = static_cast<int64_t>(k) * 5000000;
    s.p_w_b = Eigen::Vector3d(std::cos(M_PI * t), std::sin(M_PI * t), 0.2 * t);
    s.q_w_b = Eigen::Quaterniond(Eigen::AngleAxisd(t, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(0.3 * std::sin(2.0 * t), Eigen::Vector3d::UnitX()));
    samples.push_back(s);
  }
  FitOptions options;
  FitReport report;
  const auto fit = FitTrajectory(samples, options, &report);
  ASSERT_TRUE(fit);
  EXPECT_EQ(report.num_samples, samples.size());
  // Measured: position RMS 7.2e-8 m, rotation RMS 2.8e-8 rad, velocity error 1.6e-5 m/s; bounds ~5x.
  EXPECT_LT(report.rms_position_m, 4e-7);
  EXPECT_LT(report.rms_rotation_rad, 1.5e-7);
  // The fitted velocity follows the analytic one.
  const Eigen::Vector3d v = *fit->Velocity(SecToNs(2.0));
  EXPECT_LT((v - Eigen::Vector3d(-M_PI * std::sin(2.0 * M_PI), M_PI * std::cos(2.0 * M_PI), 0.2)).norm(), 1e-4);
}

TEST(FitTrajectory, RejectsUnsortedOrTooFewSamples) {
  FitOptions options;
  EXPECT_FALSE(FitTrajectory({}, options).has_value());
  EXPECT_FALSE(FitTrajectory({TimedPose{}}, options).has_value());
  TimedPose a, b;
  a.t_ns = 10;
  b.t_ns = 10;
  EXPECT_FALSE(FitTrajectory({a, b}, options).has_value());
  b.t_ns = 5;
  EXPECT_FALSE(FitTrajectory({a, b}, options).has_value());
}

}  // namespace
}  // namespace clic::spline
