#include "clic/estimator/imu_buffer.h"

#include <string>

#include "clic/common/time.h"

namespace clic::estimator {

bool ImuBuffer::Add(const ImuSample& s, Timing* timing) {
  // Samples no estimate can use: dropped, each cause reported once (with how it was recognized).
  if (!s.gyro.allFinite() || !s.accel.allFinite()) {
    ++dropped_;
    log_.LogOnce(LogLevel::kWarn, "imu-nonfinite", "an IMU sample with a NaN or infinite value (at " +
                 std::to_string(s.t_ns) + " ns): dropped, as is every such sample (reported once)");
    return false;
  }
  if (s.t_ns <= 0) {
    ++dropped_;
    log_.LogOnce(LogLevel::kWarn, "imu-zero-stamp", "an IMU sample stamped " + std::to_string(s.t_ns) +
                 " ns (zero or negative: no clock): dropped, as is every such sample (reported once)");
    return false;
  }
  if (s.gyro.cwiseAbs().maxCoeff() >= o_.max_gyro || s.accel.cwiseAbs().maxCoeff() >= o_.max_accel) {
    ++dropped_;
    log_.LogOnce(LogLevel::kWarn, "imu-saturated", "a saturated IMU sample at " + std::to_string(s.t_ns) +
                 " ns (a component at or beyond imu.max_gyro = " + std::to_string(o_.max_gyro) +
                 " rad/s or imu.max_accel = " + std::to_string(o_.max_accel) +
                 " m/s^2): dropped, as is every such sample (reported once)");
    return false;
  }
  if (!samples_.empty() && s.t_ns <= samples_.back().t_ns) {
    ++dropped_;
    log_.LogOnce(LogLevel::kWarn, "imu-out-of-order", "IMU sample at " + std::to_string(s.t_ns) +
                 " ns is not newer than the previous one: dropped, as is every such sample (reported once)");
    return false;
  }
  if (!samples_.empty() && s.t_ns - samples_.back().t_ns > SecToNs(max_gap_s_)) {
    ++timing->imu_gaps;
    log_.LogOnce(LogLevel::kWarn, "imu-gap", "IMU: no sample for " +
                 std::to_string(NsToSec(s.t_ns - samples_.back().t_ns)) + " s (before " +
                 std::to_string(NsToSec(s.t_ns)) + " s; health.max_imu_gap_s = " + std::to_string(max_gap_s_) +
                 "): the windows in the gap go on with the LiDAR (and camera) alone; every such gap is counted in "
                 "timing.json (reported once)");
  }
  samples_.push_back(s);
  return true;
}

}  // namespace clic::estimator
