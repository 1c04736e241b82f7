#include "clic/common/imu_integration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>

namespace clic {
namespace {

Eigen::Vector3d Rate(double t) {
  return Eigen::Vector3d(2.0 * std::sin(2 * M_PI * 1.3 * t), 1.5 * std::sin(2 * M_PI * 2.1 * t + 1.0),
                         std::sin(2 * M_PI * 3.4 * t + 2.0));
}

/// The exact rotation over [a, b] (s), finely integrated.
Eigen::Quaterniond Exact(double a, double b) {
  Eigen::Quaterniond R = Eigen::Quaterniond::Identity();
  const int n = 20000;
  for (int k = 0; k < n; ++k) R = R * so3::Exp((Rate(a + (k + 0.5) * (b - a) / n) * ((b - a) / n)).eval());
  return R;
}

TEST(IntegrateGyro, SamplesAtTheirInstantGiveTheRotationWithoutHalfASampleDelay) {
  std::deque<ImuSample> samples;  // 100 Hz, the rate at each stamp, stamps 3 ms behind the time
  const int64_t offset = 3000000;
  for (int k = 0; k <= 300; ++k) samples.push_back({k * 10000000LL - offset, Rate(k * 0.01), Eigen::Vector3d::Zero()});
  for (double a : {0.503, 1.2, 2.0}) {
    const double b = a + 1.0 / 30.0;  // one image interval
    const auto R = IntegrateGyro(samples, std::llround(a * 1e9), std::llround(b * 1e9), Eigen::Vector3d::Zero(), offset);
    ASSERT_TRUE(R);
    const double error = so3::Log((Exact(a, b).conjugate() * *R).normalized()).norm();
    // Measured: < 0.3 mrad; the sample-and-hold integration is off by |w| * 5 ms (~10 mrad here).
    EXPECT_LT(error, 1e-3) << "at " << a << " s";
  }
  // A bias is subtracted; nothing before the first sample or for an empty interval.
  const Eigen::Vector3d bias(0.01, -0.02, 0.03);
  std::deque<ImuSample> biased = samples;
  for (ImuSample& s : biased) s.gyro += bias;
  const auto R = IntegrateGyro(biased, 1000000000, 1100000000, bias, offset);
  const auto R0 = IntegrateGyro(samples, 1000000000, 1100000000, Eigen::Vector3d::Zero(), offset);
  EXPECT_LT(so3::Log((R->conjugate() * *R0).normalized()).norm(), 1e-12);
  EXPECT_FALSE(IntegrateGyro(samples, -offset - 1, 1000000, Eigen::Vector3d::Zero(), offset));
  EXPECT_FALSE(IntegrateGyro(samples, 1000000, 1000000, Eigen::Vector3d::Zero(), offset));
}

}  // namespace
}  // namespace clic
