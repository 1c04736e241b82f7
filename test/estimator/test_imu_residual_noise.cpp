// The IMU factors' noise from their residuals (imu.adaptive_noise).
#include <gtest/gtest.h>

#include <random>

#include "clic/estimator/imu_residual_noise.h"

namespace clic::estimator {
namespace {

const factor::ImuNoise kWhite{0.002, 0.02};

/// A window of n samples with N(0, sigma) residuals per axis.
std::vector<Eigen::Vector3d> Residuals(int n, double sigma, std::mt19937* rng) {
  std::normal_distribution<double> g(0.0, sigma);
  std::vector<Eigen::Vector3d> r(static_cast<size_t>(n));
  for (auto& x : r) x = Eigen::Vector3d(g(*rng), g(*rng), g(*rng));
  return r;
}

TEST(ImuResidualNoise, ResidualsAtTheWhiteNoiseKeepIt) {
  ImuResidualNoise noise(kWhite, true, 1.0, 50.0);
  std::mt19937 rng(1);
  for (int w = 0; w < 200; ++w) noise.Update(Residuals(60, 0.002, &rng), Residuals(60, 0.02, &rng), 0.12);
  // The mean square of white residuals scatters about the white variance: never much above it.
  EXPECT_LT(noise.GyroScale(), 1.05);
  EXPECT_LT(noise.AccelScale(), 1.05);
  EXPECT_GE(noise.GyroScale(), 1.0);  // never below the white noise
  EXPECT_GE(noise.AccelScale(), 1.0);
}

TEST(ImuResidualNoise, LargerResidualsRaiseTheNoiseToTheirLevelOverTheMemory) {
  ImuResidualNoise noise(kWhite, true, 1.0, 50.0);
  std::mt19937 rng(2);
  // Five times the gyro's white noise, eight times the accelerometer's (what a spline cannot follow).
  noise.Update(Residuals(60, 0.010, &rng), Residuals(60, 0.16, &rng), 0.12);
  // One window of 0.12 s moves the mean square 12 % of the way: sqrt(1 + 0.12 * 24) ~ 1.97.
  EXPECT_NEAR(noise.GyroScale(), 1.97, 0.15);
  for (int w = 0; w < 100; ++w) noise.Update(Residuals(60, 0.010, &rng), Residuals(60, 0.16, &rng), 0.12);
  EXPECT_NEAR(noise.GyroScale(), 5.0, 0.25);
  EXPECT_NEAR(noise.AccelScale(), 8.0, 0.4);
  EXPECT_NEAR(noise.Current().gyro_sigma, 0.010, 0.0005);
  // And back once the motion calms down.
  for (int w = 0; w < 100; ++w) noise.Update(Residuals(60, 0.002, &rng), Residuals(60, 0.02, &rng), 0.12);
  EXPECT_LT(noise.GyroScale(), 1.05);
}

TEST(ImuResidualNoise, CappedAtMaxScaleAndOffWhenDisabled) {
  ImuResidualNoise capped(kWhite, true, 0.12, 10.0);
  ImuResidualNoise off(kWhite, false, 0.12, 10.0);
  std::mt19937 rng(3);
  for (int w = 0; w < 20; ++w) {
    const auto g = Residuals(60, 1.0, &rng), a = Residuals(60, 10.0, &rng);
    capped.Update(g, a, 0.12);
    off.Update(g, a, 0.12);
  }
  EXPECT_DOUBLE_EQ(capped.GyroScale(), 10.0);
  EXPECT_DOUBLE_EQ(capped.AccelScale(), 10.0);
  EXPECT_DOUBLE_EQ(off.Current().gyro_sigma, kWhite.gyro_sigma);
  EXPECT_DOUBLE_EQ(off.Current().accel_sigma, kWhite.accel_sigma);
}

TEST(ImuResidualNoise, AWindowWithoutSamplesChangesNothing) {
  ImuResidualNoise noise(kWhite, true, 1.0, 50.0);
  std::mt19937 rng(4);
  noise.Update(Residuals(60, 0.010, &rng), Residuals(60, 0.16, &rng), 0.12);
  const double before = noise.GyroScale();
  noise.Update({}, {}, 0.12);
  EXPECT_DOUBLE_EQ(noise.GyroScale(), before);
}

}  // namespace
}  // namespace clic::estimator
