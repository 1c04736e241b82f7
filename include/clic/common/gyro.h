#pragma once
/// The rotation a gyro measures over an interval: R_from_to = prod Exp((w - b) dt), with each
/// sample the rate at its own instant (as the IMU samples it, and as the IMU factor reads it) and
/// the rate linear between samples, taken at the middle of each piece (held before the first and
/// after the last sample). Holding each sample's rate until the next one instead would delay the
/// rotation by half a sample period: 5 ms at 100 Hz, as much as the camera time offsets sought.
#include <Eigen/Geometry>

#include <algorithm>
#include <optional>

#include "clic/common/types.h"
#include "clic/lie/so3.h"

namespace clic {

/// samples: ascending stamps (any random-access container of ImuSample); from/to on the clock the
/// stamps are on after adding offset_ns (stamp + offset_ns = time). Nothing if the first sample is
/// after from_ns or the interval is empty.
template <class Samples>
std::optional<Eigen::Quaterniond> IntegrateGyro(const Samples& samples, int64_t from_ns, int64_t to_ns,
                                                const Eigen::Vector3d& bias, int64_t offset_ns = 0) {
  if (samples.empty() || samples.front().t_ns + offset_ns > from_ns || to_ns <= from_ns) return std::nullopt;
  const auto time = [&](size_t k) { return samples[k].t_ns + offset_ns; };
  // The last sample at or before from_ns.
  const auto it = std::upper_bound(samples.begin(), samples.end(), from_ns - offset_ns,
                                   [](int64_t t, const ImuSample& s) { return t < s.t_ns; });
  Eigen::Quaterniond R = Eigen::Quaterniond::Identity();
  for (size_t k = static_cast<size_t>(it - samples.begin()) - 1; k < samples.size() && time(k) < to_ns; ++k) {
    const bool last = k + 1 == samples.size();
    const int64_t a = std::max(from_ns, time(k)), b = last ? to_ns : std::min(to_ns, time(k + 1));
    if (b <= a) continue;
    Eigen::Vector3d w = samples[k].gyro;
    if (!last) {
      const double s = (0.5 * static_cast<double>(a + b) - static_cast<double>(time(k))) /
                       static_cast<double>(time(k + 1) - time(k));
      w += s * (samples[k + 1].gyro - samples[k].gyro);
    }
    R = R * so3::Exp(((w - bias) * (static_cast<double>(b - a) * 1e-9)).eval());
  }
  return R.normalized();
}

}  // namespace clic
