#pragma once
/// The one IMU integrator (strapdown) of the project: the window initialization, the odometry
/// propagation past the last solved window, a reseed after a divergence and the tracker's gyro
/// prediction all use it. Each sample is the rate and the specific force at its own instant (as
/// the IMU samples them, and as the IMU factor reads them), linear between samples and taken at the
/// middle of each piece; held before the first sample and after the last. Holding each sample's
/// rate until the next one instead would delay the rotation by half a sample period (5 ms at
/// 100 Hz, as much as the time offsets sought).
///
/// Clocks: the state's times are on the estimator's clock (the LiDAR's); a sample's time on it is
/// its stamp plus offset_ns (the IMU time offset t_I).
#include <Eigen/Geometry>

#include <algorithm>
#include <optional>

#include "clic/common/types.h"
#include "clic/lie/so3.h"

namespace clic {

/// Pose and velocity of the IMU in the world at t_ns.
struct ImuKinematics {
  int64_t t_ns = 0;
  Eigen::Quaterniond q_w_i = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_w_i = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
};

struct ImuBiases {
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
};

namespace imu_detail {

/// Calls piece(a, b, w, f) for each piece of [from_ns, to_ns) between consecutive sample times,
/// with the rate w and specific force f at the piece's middle. False (and no call) if the interval
/// is empty or there is no sample, or if the first sample is after from_ns unless
/// hold_first (the first sample's values from from_ns to it).
template <class Samples, class Piece>
bool ForEachPiece(const Samples& samples, int64_t from_ns, int64_t to_ns, int64_t offset_ns, bool hold_first,
                  Piece&& piece) {
  if (samples.empty() || to_ns <= from_ns) return false;
  const auto time = [&](size_t k) { return samples[k].t_ns + offset_ns; };
  if (time(0) > from_ns) {
    if (!hold_first) return false;
    const int64_t b = std::min(to_ns, time(0));
    piece(from_ns, b, samples[0].gyro, samples[0].accel);
    from_ns = b;
    if (from_ns >= to_ns) return true;
  }
  // The last sample at or before from_ns.
  const auto it = std::upper_bound(samples.begin(), samples.end(), from_ns - offset_ns,
                                   [](int64_t t, const ImuSample& s) { return t < s.t_ns; });
  for (size_t k = static_cast<size_t>(it - samples.begin()) - 1; k < samples.size() && time(k) < to_ns; ++k) {
    const bool last = k + 1 == samples.size();
    const int64_t a = std::max(from_ns, time(k)), b = last ? to_ns : std::min(to_ns, time(k + 1));
    if (b <= a) continue;
    Eigen::Vector3d w = samples[k].gyro, f = samples[k].accel;
    if (!last) {
      const double s = (0.5 * static_cast<double>(a + b) - static_cast<double>(time(k))) /
                       static_cast<double>(time(k + 1) - time(k));
      w += s * (samples[k + 1].gyro - samples[k].gyro);
      f += s * (samples[k + 1].accel - samples[k].accel);
    }
    piece(a, b, w, f);
  }
  return true;
}

}  // namespace imu_detail

/// The rotation R_from_to the gyro measures over [from_ns, to_ns) (samples: ascending stamps, any
/// random-access container of ImuSample). Nothing if the first sample is after from_ns or the
/// interval is empty.
template <class Samples>
std::optional<Eigen::Quaterniond> IntegrateGyro(const Samples& samples, int64_t from_ns, int64_t to_ns,
                                                const Eigen::Vector3d& bias, int64_t offset_ns = 0) {
  Eigen::Quaterniond R = Eigen::Quaterniond::Identity();
  const bool ok = imu_detail::ForEachPiece(samples, from_ns, to_ns, offset_ns, false,
                                           [&](int64_t a, int64_t b, const Eigen::Vector3d& w, const Eigen::Vector3d&) {
                                             R = R * so3::Exp(((w - bias) * (static_cast<double>(b - a) * 1e-9)).eval());
                                           });
  if (!ok) return std::nullopt;
  return R.normalized();
}

/// Advances x to to_ns with the samples (gravity g in the world, e.g. (0, 0, -9.81)): the rotation
/// by the rate, the velocity and position by the specific force rotated at the middle of each
/// piece. False (x unchanged) if to_ns <= x->t_ns, there is no sample, or the first is after
/// x->t_ns unless hold_first (the first sample's values until it).
template <class Samples>
bool IntegrateImu(const Samples& samples, int64_t to_ns, const ImuBiases& bias, const Eigen::Vector3d& g,
                  int64_t offset_ns, ImuKinematics* x, bool hold_first = false) {
  ImuKinematics y = *x;
  const bool ok = imu_detail::ForEachPiece(
      samples, x->t_ns, to_ns, offset_ns, hold_first,
      [&](int64_t a, int64_t b, const Eigen::Vector3d& w, const Eigen::Vector3d& f) {
        const double dt = static_cast<double>(b - a) * 1e-9;
        const Eigen::Quaterniond q_next = (y.q_w_i * so3::Exp(((w - bias.gyro) * dt).eval())).normalized();
        const Eigen::Vector3d acc = y.q_w_i.slerp(0.5, q_next) * (f - bias.accel) + g;
        y.p_w_i += y.v_w * dt + 0.5 * acc * dt * dt;
        y.v_w += acc * dt;
        y.q_w_i = q_next;
      });
  if (!ok) return false;
  y.t_ns = to_ns;
  *x = y;
  return true;
}

}  // namespace clic
