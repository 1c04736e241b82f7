#include "clic/estimator/odometry_predictor.h"

#include "clic/common/imu_integration.h"
#include "clic/common/time.h"

namespace clic::estimator {

void Propagate(const std::deque<ImuSample>& samples, int64_t to_ns, int64_t offset_ns, const Eigen::Vector3d& gravity,
               WindowState* x) {
  ImuKinematics k;
  k.t_ns = x->t_ns;
  k.q_w_i = x->q_w_i;
  k.p_w_i = x->p_w_i;
  k.v_w = x->v_w;
  if (!IntegrateImu(samples, to_ns, ImuBiases{x->gyro_bias, x->accel_bias}, gravity, offset_ns, &k, true)) return;
  x->t_ns = k.t_ns;
  x->q_w_i = k.q_w_i;
  x->p_w_i = k.p_w_i;
  x->v_w = k.v_w;
}

void OdometryPredictor::AddImu(const ImuSample& s, double imu_time_offset_s, const Eigen::Vector3d& gravity) {
  if (!predicted_ || !(recent_.empty() || s.t_ns > recent_.back().t_ns)) return;
  recent_.push_back(s);
  PredictToNewest(imu_time_offset_s, gravity);
}

void OdometryPredictor::Restart(const std::optional<WindowState>& state, double imu_time_offset_s,
                                const Eigen::Vector3d& gravity) {
  predicted_ = state;
  if (!predicted_) return;
  // Two seconds are kept, so that a second run whose last window is older than the first's still
  // finds the samples past it.
  while (!recent_.empty() && recent_.front().t_ns <= predicted_->t_ns - SecToNs(2.0)) recent_.pop_front();
  PredictToNewest(imu_time_offset_s, gravity);
}

void OdometryPredictor::PredictToNewest(double imu_time_offset_s, const Eigen::Vector3d& gravity) {
  stamp_ns_ = -1;
  if (recent_.empty()) return;
  const int64_t offset = SecToNs(imu_time_offset_s);
  if (recent_.back().t_ns + offset <= predicted_->t_ns) return;
  Propagate(recent_, recent_.back().t_ns + offset, offset, gravity, &*predicted_);
  stamp_ns_ = recent_.back().t_ns;
}

}  // namespace clic::estimator
