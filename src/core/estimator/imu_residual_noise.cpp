#include "clic/estimator/imu_residual_noise.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace clic::estimator {
namespace {

/// Mean square per axis of a set of 3-vectors.
double MeanSquare(const std::vector<Eigen::Vector3d>& r) {
  double sum = 0.0;
  for (const Eigen::Vector3d& x : r) sum += x.squaredNorm();
  return sum / (3.0 * static_cast<double>(r.size()));
}

/// N times the mean square per axis of their mean: the variance a sample would need for N
/// independent ones to vary as much as the mean does (equal to MeanSquare for white residuals,
/// up to N times more where they are correlated within the window).
double CorrelatedSquare(const std::vector<Eigen::Vector3d>& r) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& x : r) mean += x;
  const double n = static_cast<double>(r.size());
  mean /= n;
  return n * mean.squaredNorm() / 3.0;
}

}  // namespace

ImuResidualNoise::ImuResidualNoise(const factor::ImuNoise& white, bool enabled, double memory_s, double max_scale)
    : white_(white),
      current_(white),
      enabled_(enabled),
      memory_s_(memory_s),
      max_scale_(std::max(1.0, max_scale)),
      gyro_ms_(white.gyro_sigma * white.gyro_sigma),
      accel_ms_(white.accel_sigma * white.accel_sigma) {}

void ImuResidualNoise::Update(const std::vector<Eigen::Vector3d>& gyro_residuals,
                              const std::vector<Eigen::Vector3d>& accel_residuals, double window_s) {
  if (!enabled_ || gyro_residuals.empty() || accel_residuals.empty()) return;
  // An exponential average over about memory_s of windows.
  const double alpha = std::min(1.0, window_s / std::max(memory_s_, 1e-9));
  const bool corr = false;
  gyro_ms_ += alpha * ((corr ? std::max(MeanSquare(gyro_residuals), CorrelatedSquare(gyro_residuals)) : MeanSquare(gyro_residuals)) - gyro_ms_);
  accel_ms_ += alpha * ((corr ? std::max(MeanSquare(accel_residuals), CorrelatedSquare(accel_residuals)) : MeanSquare(accel_residuals)) - accel_ms_);
  current_.gyro_sigma = std::clamp(std::sqrt(gyro_ms_), white_.gyro_sigma, max_scale_ * white_.gyro_sigma);
  current_.accel_sigma = std::clamp(std::sqrt(accel_ms_), white_.accel_sigma, max_scale_ * white_.accel_sigma);
}

}  // namespace clic::estimator
