#include "clic/estimator/pose_output.h"

#include <algorithm>

#include "clic/common/time.h"

namespace clic::estimator {

PoseOutput::PoseOutput(double rate_hz) : step_ns_(SecToNs(1.0 / rate_hz)) {}

void PoseOutput::Start(int64_t t0_ns) {
  next_ns_ = t0_ns;
  final_ns_ = t0_ns;
}

void PoseOutput::MarkFinal(int64_t t_ns) { final_ns_ = std::max(final_ns_, t_ns); }

void PoseOutput::Emit(const spline::CubicTrajectory& trajectory, int64_t until_ns,
                      std::vector<spline::TimedPose>* out) {
  for (; next_ns_ < until_ns; next_ns_ += step_ns_) {
    const auto pose = trajectory.PoseAt(next_ns_);
    if (!pose) break;
    if (first_ns_ < 0) first_ns_ = next_ns_;
    out->push_back({next_ns_, pose->q_w_b, pose->p_w_b});
  }
}

std::vector<spline::TimedPose> PoseOutput::Again(const spline::CubicTrajectory& trajectory) const {
  std::vector<spline::TimedPose> out;
  if (first_ns_ < 0) return out;
  for (int64_t t = first_ns_; t < next_ns_; t += step_ns_) {
    const auto pose = trajectory.PoseAt(t);
    if (pose) out.push_back({t, pose->q_w_b, pose->p_w_b});
  }
  return out;
}

}  // namespace clic::estimator
