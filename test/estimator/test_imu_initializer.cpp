// The static IMU initialization: gravity direction, gyro bias and the part of the accelerometer
// bias a static period can show (along gravity); a moving sensor is not taken for a static one.
#include "clic/estimator/imu_initializer.h"

#include <gtest/gtest.h>

#include <random>

#include "clic/common/time.h"
#include "clic/lie/so3.h"

namespace clic::estimator {
namespace {

constexpr double kG = 9.81;

/// Static samples at 400 Hz of a sensor with attitude R_w_b and biases, plus white noise.
std::optional<InitialState> RunStatic(const Eigen::Quaterniond& R_w_b, const Eigen::Vector3d& bg,
                                      const Eigen::Vector3d& ba, double seconds, std::mt19937* rng) {
  ImuInitializer init(InitializerOptions{}, Logger(nullptr, LogLevel::kWarn));
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d f = R_w_b.conjugate() * Eigen::Vector3d(0.0, 0.0, kG);
  for (int k = 0; k < static_cast<int>(seconds * 400); ++k) {
    ImuSample s;
    s.t_ns = 1000000000LL + k * 2500000LL;
    s.gyro = bg + 0.01 * Eigen::Vector3d(n(*rng), n(*rng), n(*rng));
    s.accel = f + ba + 0.05 * Eigen::Vector3d(n(*rng), n(*rng), n(*rng));
    if (auto state = init.Add(s)) return state;
  }
  return std::nullopt;
}

TEST(ImuInitializer, GravityGyroBiasAndTheAccelerometerBiasAlongGravity) {
  std::mt19937 rng(5);
  const Eigen::Quaterniond R_w_b = so3::Exp(Eigen::Vector3d(0.3, -0.2, 1.1));
  const Eigen::Vector3d bg(0.004, -0.002, 0.003);
  const Eigen::Vector3d up = R_w_b.conjugate() * Eigen::Vector3d::UnitZ();  // the specific force's direction
  const Eigen::Vector3d across = up.unitOrthogonal();
  const Eigen::Vector3d ba = 0.12 * up + 0.08 * across;
  const auto state = RunStatic(R_w_b, bg, ba, 1.0, &rng);
  ASSERT_TRUE(state.has_value());
  // 200 samples of 0.01 rad/s and 0.05 m/s^2 noise: standard errors 7e-4 and 3.5e-3.
  EXPECT_LT((state->gyro_bias - bg).norm(), 3e-3);
  // Along gravity the bias shows in the magnitude; across it, it is a tilt of ~0.08 / g.
  EXPECT_NEAR(state->accel_bias.dot(up), 0.12, 0.015);
  EXPECT_LT((state->accel_bias - state->accel_bias.dot(up) * up).norm(), 1e-3);
  const Eigen::Vector3d z_true = R_w_b * up, z_init = state->q_w_i * up;
  const double tilt = std::acos(std::min(1.0, z_true.dot(z_init)));
  EXPECT_NEAR(tilt, 0.08 / kG, 2e-3);
  EXPECT_LT((state->q_w_i * (state->accel_mean - state->accel_bias)).normalized().head<2>().norm(), 1e-9);
}

// The estimator's prior on the initial gyro bias is the static mean's standard error,
// gyro_std / sqrt(samples): both must describe the window averaged.
TEST(ImuInitializer, ReportsWhatTheGyroBiasIsKnownTo) {
  std::mt19937 rng(7);
  const auto state = RunStatic(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.002, 0.0, -0.001),
                               Eigen::Vector3d::Zero(), 1.0, &rng);
  ASSERT_TRUE(state.has_value());
  EXPECT_EQ(state->samples, 201);  // 0.5 s at 400 Hz, both ends included
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(state->gyro_std[i], 0.01, 0.0015) << "axis " << i;
}

TEST(ImuInitializer, AMovingSensorIsNotStatic) {
  std::mt19937 rng(6);
  ImuInitializer init(InitializerOptions{}, Logger(nullptr, LogLevel::kWarn));
  for (int k = 0; k < 800; ++k) {
    ImuSample s;
    s.t_ns = 1000000000LL + k * 2500000LL;
    s.gyro = Eigen::Vector3d(0.0, 0.0, 0.5 * std::sin(0.05 * k));  // turning back and forth
    s.accel = Eigen::Vector3d(1.5 * std::sin(0.03 * k), 0.0, kG);
    EXPECT_FALSE(init.Add(s).has_value()) << "sample " << k;
  }
  // A run that ends here says why it never initialized, with the numbers against the limits.
  const std::string status = init.Status();
  EXPECT_NE(status.find("never static"), std::string::npos) << status;
  EXPECT_NE(status.find("gyro std"), std::string::npos) << status;
  EXPECT_NE(status.find("800 samples"), std::string::npos) << status;
}

TEST(ImuInitializer, AVibratingSensorStandingStillIsStatic) {
  // A drone standing with its motors running: 1.5 m/s^2 RMS of 100-250 Hz vibration on the
  // accelerometer, 0.03 rad/s on the gyro, sampled at 400 Hz. The samples' deviations are far
  // above the limits (0.3 m/s^2, 0.05 rad/s); those of 50 ms means are not.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  struct Tone {
    int axis;
    double f, phase;
  };
  std::vector<Tone> tones;
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < 6; ++k) tones.push_back({axis, 100.0 + 150.0 * u(rng), 2 * M_PI * u(rng)});
  }
  const Eigen::Vector3d tilted = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()).inverse() * Eigen::Vector3d(0, 0, kG);
  const auto run = [&](double block_s) {
    InitializerOptions o;
    o.block_s = block_s;
    ImuInitializer init(o, Logger(nullptr, LogLevel::kError));
    for (int k = 0; k < 800; ++k) {
      ImuSample s;
      s.t_ns = 1000000000LL + k * 2500000LL;
      s.accel = tilted;
      s.gyro = Eigen::Vector3d(0.002, -0.001, 0.003);
      for (const Tone& t : tones) {
        const double v = std::sin(2 * M_PI * t.f * NsToSec(s.t_ns) + t.phase);
        s.accel(t.axis) += 1.5 / std::sqrt(3.0) * v;
        s.gyro(t.axis) += 0.03 / std::sqrt(3.0) * v;
      }
      if (auto state = init.Add(s)) return state;
    }
    return std::optional<InitialState>();
  };
  const auto state = run(0.05);
  ASSERT_TRUE(state.has_value());
  EXPECT_GT(state->accel_std.maxCoeff(), 1.0);  // the samples' own deviation stays what it was
  EXPECT_LT(std::abs(state->accel_mean.normalized().dot(tilted.normalized()) - 1.0), 1e-4);
  EXPECT_LT((state->gyro_bias - Eigen::Vector3d(0.002, -0.001, 0.003)).norm(), 2e-3);
  EXPECT_FALSE(run(0.0).has_value());  // judged on the samples, never static
}

TEST(ImuInitializer, SaysWhyItHasNotInitialized) {
  ImuInitializer init(InitializerOptions{}, Logger(nullptr, LogLevel::kWarn));
  EXPECT_EQ(init.Status(), "no IMU sample arrived");
  // 0.3 s of a still sensor (a bag too short): the window needs 0.5 s.
  for (int k = 0; k < 120; ++k) {
    ImuSample s;
    s.t_ns = 1000000000LL + k * 2500000LL;
    s.accel = Eigen::Vector3d(0.0, 0.0, kG);
    ASSERT_FALSE(init.Add(s).has_value());
  }
  const std::string status = init.Status();
  EXPECT_NE(status.find("span 0.2975 s"), std::string::npos) << status;
  EXPECT_NE(status.find("needs 0.5 s"), std::string::npos) << status;
}

TEST(ImuInitializer, ASteadyTurnIsNotStatic) {
  // A smooth yaw at 0.08 rad/s with the usual noise: the standard deviations look static, the
  // mean rate does not (a gyro bias that large is none of a common IMU's).
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0.0, 1.0);
  ImuInitializer init(InitializerOptions{}, Logger(nullptr, LogLevel::kWarn));
  for (int k = 0; k < 800; ++k) {
    ImuSample s;
    s.t_ns = 1000000000LL + k * 2500000LL;
    s.gyro = Eigen::Vector3d(0.0, 0.0, 0.08) + 0.01 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    s.accel = Eigen::Vector3d(0.0, 0.0, kG) + 0.05 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    EXPECT_FALSE(init.Add(s).has_value()) << "sample " << k;
  }
  // The same sensor standing still, with a gyro bias of 0.02 rad/s: static.
  EXPECT_TRUE(RunStatic(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.0, 0.02, -0.02), Eigen::Vector3d::Zero(),
                        1.0, &rng)
                  .has_value());
}

}  // namespace
}  // namespace clic::estimator
