#include "clic/factor/imu_factor.h"

#include <gtest/gtest.h>

#include "clic/spline/trajectory.h"
#include "support/factor_check.h"
#include "support/random_state.h"

namespace clic::factor {
namespace {

using test::RotationCase;
constexpr double kDtNs = 30000000.0;
const Eigen::Vector3d kGravity(0.0, 0.0, -9.81);

std::vector<double*> ImuParams(test::Knots& k, Eigen::Vector3d& bg, Eigen::Vector3d& ba, double& t_i,
                               Eigen::Vector2d& tilt) {
  std::vector<double*> params = k.Segment(0);
  params.push_back(bg.data());
  params.push_back(ba.data());
  params.push_back(&t_i);
  params.push_back(tilt.data());
  return params;
}

TEST(ImuFactor, JacobiansMatchNumericIncludingTheTimeOffsetAndTheGravityTilt) {
  std::mt19937 rng(91);
  const ImuNoise noise = ImuNoise::FromDensities(1e-3, 1e-2, 400.0);
  for (RotationCase c : {RotationCase::kRandom, RotationCase::kZero, RotationCase::kNearPi}) {
    for (double u : test::HardUs()) {
      for (double t_i : {0.0, 4e-3, -7e-3}) {
        test::Knots k = test::RandomKnots(rng, 4, c);
        Eigen::Vector3d bg = test::RandomVector(rng, 0.01), ba = test::RandomVector(rng, 0.1);
        const SplineTime time{0, u * kDtNs};
        const ImuFactor f(time, kDtNs, test::RandomVector(rng), test::RandomVector(rng, 9.0), kGravity, noise);
        double offset = t_i;
        Eigen::Vector2d tilt = Eigen::Vector2d(0.02, -0.05) * (t_i * 1e3);  // zero with t_i = 0
        const auto params = ImuParams(k, bg, ba, offset, tilt);
        const std::set<const double*> quats(params.begin(), params.begin() + 4);
        const auto check = test::CheckJacobians(f, params, quats);
        EXPECT_LT(check.max_error, 1e-6) << test::Name(c) << " u=" << u << " t_I=" << t_i << "\n" << check.report;
      }
    }
  }
}

TEST(ImuFactor, ResidualVanishesForTheMeasurementsOfTheSpline) {
  // Measurements generated from the spline at tau = t + t_I (via the trajectory class) plus biases.
  std::mt19937 rng(92);
  test::Knots k = test::RandomKnots(rng, 4, RotationCase::kRandom);
  spline::CubicTrajectory traj(static_cast<int64_t>(kDtNs), 0);
  for (int i = 0; i < 4; ++i) traj.PushKnot(k.q[i], k.p[i]);
  Eigen::Vector3d bg(0.01, -0.02, 0.005), ba(0.1, 0.05, -0.2);
  double t_i = 0.004;
  Eigen::Vector2d tilt(0.03, -0.01);
  const int64_t t_ns = 11000000;
  const int64_t tau = t_ns + 4000000;
  const Eigen::Vector3d w = *traj.AngularVelocity(tau);
  // Gravity tilted about the world x and y axes by tilt.
  const Eigen::Vector3d g = so3::Exp(Eigen::Vector3d(tilt.x(), tilt.y(), 0.0)) * kGravity;
  const Eigen::Vector3d f = traj.Rotation(tau)->conjugate() * (*traj.Acceleration(tau) - g);
  const ImuFactor factor(SplineTime{0, static_cast<double>(t_ns)}, kDtNs, w + bg, f + ba, kGravity,
                         ImuNoise::FromDensities(1e-3, 1e-2, 400.0));
  EXPECT_LT(test::EvaluateResiduals(factor, ImuParams(k, bg, ba, t_i, tilt)).norm(), 1e-8);
  // A gyro error of one sigma gives a residual of one.
  const ImuNoise noise = ImuNoise::FromDensities(1e-3, 1e-2, 400.0);
  const ImuFactor off(SplineTime{0, static_cast<double>(t_ns)}, kDtNs,
                      w + bg + Eigen::Vector3d(noise.gyro_sigma, 0, 0), f + ba, kGravity, noise);
  EXPECT_NEAR(test::EvaluateResiduals(off, ImuParams(k, bg, ba, t_i, tilt))[0], -1.0, 1e-8);
  // At zero tilt the accelerometer residual is the gravity difference in sigmas.
  Eigen::Vector2d level = Eigen::Vector2d::Zero();
  EXPECT_NEAR(test::EvaluateResiduals(factor, ImuParams(k, bg, ba, t_i, level)).norm(), (g - kGravity).norm() / noise.accel_sigma,
              1e-8);
}

TEST(ImuNoise, DiscreteSigmaIsDensityTimesSqrtRate) {
  const ImuNoise n = ImuNoise::FromDensities(2e-4, 1.2e-3, 100.0);
  EXPECT_DOUBLE_EQ(n.gyro_sigma, 2e-3);
  EXPECT_DOUBLE_EQ(n.accel_sigma, 1.2e-2);
}

TEST(BiasRandomWalkFactor, ResidualAndJacobians) {
  std::mt19937 rng(93);
  Eigen::Vector3d bg0 = test::RandomVector(rng, 0.01), ba0 = test::RandomVector(rng, 0.1);
  Eigen::Vector3d bg1 = test::RandomVector(rng, 0.01), ba1 = test::RandomVector(rng, 0.1);
  const double dt = 0.12;
  const BiasRandomWalkFactor f(3.4e-6, 3.9e-4, dt);
  std::vector<double*> params = {bg0.data(), ba0.data(), bg1.data(), ba1.data()};
  const Eigen::VectorXd r = test::EvaluateResiduals(f, params);
  EXPECT_LT((r.head<3>() - (bg1 - bg0) / (3.4e-6 * std::sqrt(dt))).norm(), 1e-6 * r.head<3>().norm());
  EXPECT_LT((r.tail<3>() - (ba1 - ba0) / (3.9e-4 * std::sqrt(dt))).norm(), 1e-9 * r.tail<3>().norm());
  EXPECT_LT(test::CheckJacobians(f, params, {}).max_error, 1e-6);
}

}  // namespace
}  // namespace clic::factor
