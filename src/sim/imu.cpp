#include <cmath>
#include <utility>

#include "clic/sim/sensors.h"

namespace clic::sim {

ImuSimulator::ImuSimulator(const ImuSpec& spec, const Eigen::Vector3d& gyro_bias, const Eigen::Vector3d& accel_bias,
                           uint64_t seed, bool noise, ImuErrors errors)
    : spec_(spec), errors_(std::move(errors)), bg_(gyro_bias), ba_(accel_bias), rng_(seed), noise_(noise) {}

std::optional<ImuSample> ImuSimulator::Sample(const spline::CubicTrajectory& traj, const Eigen::Matrix3d& R_imu_lidar,
                                              int64_t t_ns) {
  const auto sp = traj.Locate(t_ns);
  if (!sp) return std::nullopt;
  std::normal_distribution<double> n(0.0, 1.0);
  auto gauss3 = [&] { return Eigen::Vector3d(n(rng_), n(rng_), n(rng_)); };
  // Bias random walk over the time since the previous sample.
  if (noise_ && last_ns_ != std::numeric_limits<int64_t>::min()) {
    const double dt = NsToSec(t_ns - last_ns_);
    bg_ += spec_.gyro_walk * std::sqrt(dt) * gauss3();
    ba_ += spec_.accel_walk * std::sqrt(dt) * gauss3();
  }
  last_ns_ = t_ns;
  const auto rot = traj.RotationSegment(*sp);
  const auto pos = traj.PositionSegment(*sp);
  const Eigen::Quaterniond q = rot.Rotation();
  const double t = NsToSec(t_ns);
  const double warm = 1.0 - std::exp(-t / errors_.drift_tau_s);
  ImuSample s;
  s.t_ns = t_ns;
  s.gyro_bias = bg_ + warm * errors_.gyro_drift;
  s.accel_bias = ba_ + warm * errors_.accel_drift;
  s.gyro = errors_.gyro_matrix * rot.AngularVelocity() + s.gyro_bias;                             // Eq. (15)
  s.accel = errors_.accel_matrix * (q.conjugate() * (pos.Acceleration() - Gravity())) + s.accel_bias;  // Eq. (16)
  for (const ImuErrors::Tone& tone : errors_.vibration) {
    (tone.gyro ? s.gyro : s.accel)(tone.axis) += tone.amplitude * std::sin(2.0 * M_PI * tone.freq_hz * t + tone.phase);
  }
  if (noise_) {
    const double sqrt_rate = std::sqrt(spec_.rate_hz);
    s.gyro += spec_.gyro_noise * sqrt_rate * gauss3();
    s.accel += spec_.accel_noise * sqrt_rate * gauss3();
  }
  if (spec_.with_orientation) {
    // LVI-SAM reads the LiDAR orientation as q_imu_msg * extQRPY^-1, so the message carries
    // R_w_lidar * extrinsicRPY.
    const Eigen::Matrix3d R_w_lidar = q.toRotationMatrix() * R_imu_lidar;
    s.orientation = Eigen::Quaterniond(R_w_lidar * spec_.orientation_extrinsic).normalized();
  }
  return s;
}

}  // namespace clic::sim
