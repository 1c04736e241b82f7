#pragma once
/// The odometry past the last solved window: its state propagated with the IMU samples that came
/// after it, on the estimator's (LiDAR) clock (a sample's time is its stamp + t_I).
#include <cstdint>
#include <deque>
#include <optional>

#include <Eigen/Core>

#include "clic/common/types.h"
#include "clic/estimator/health_monitor.h"

namespace clic::estimator {

/// Advances x to to_ns (the estimator's clock) with the samples (stamp + offset_ns = time), the
/// state's biases and the estimated world gravity: the project's one IMU integrator.
void Propagate(const std::deque<ImuSample>& samples, int64_t to_ns, int64_t offset_ns, const Eigen::Vector3d& gravity,
               WindowState* x);

class OdometryPredictor {
 public:
  /// Nothing to predict from (a new run).
  void Reset() {
    predicted_.reset();
    recent_.clear();
  }
  /// A new IMU sample (t_I: imu_time_offset_s): with a state, the prediction goes on to it.
  void AddImu(const ImuSample& s, double imu_time_offset_s, const Eigen::Vector3d& gravity);
  /// A newly solved state (nullopt: none), predicted to the newest sample after it.
  void Restart(const std::optional<WindowState>& state, double imu_time_offset_s, const Eigen::Vector3d& gravity);
  const std::optional<WindowState>& Predicted() const { return predicted_; }
  /// The stamp of the newest sample the prediction went to (-1: none past the state).
  int64_t PredictedStamp() const { return predicted_ ? stamp_ns_ : -1; }

 private:
  void PredictToNewest(double imu_time_offset_s, const Eigen::Vector3d& gravity);

  std::deque<ImuSample> recent_;  ///< the last samples (two seconds are kept past the state)
  std::optional<WindowState> predicted_;
  int64_t stamp_ns_ = -1;
};

}  // namespace clic::estimator
