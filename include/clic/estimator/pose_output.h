#pragma once
/// The estimator's output poses: IMU poses at the output rate, each emitted once, up to the time
/// before which the trajectory no longer changes (or, at the end, up to a given time); and all of
/// them again from a corrected trajectory.
#include <cstdint>
#include <vector>

#include "clic/spline/fit.h"
#include "clic/spline/trajectory.h"

namespace clic::estimator {

class PoseOutput {
 public:
  explicit PoseOutput(double rate_hz);

  /// The trajectory starts at t0_ns: the first pose is there, nothing is final yet.
  void Start(int64_t t0_ns);
  /// The trajectory no longer changes before t_ns (never moves back).
  void MarkFinal(int64_t t_ns);
  /// The poses not emitted yet before the final time ...
  void EmitFinal(const spline::CubicTrajectory& trajectory, std::vector<spline::TimedPose>* out) {
    Emit(trajectory, final_ns_, out);
  }
  /// ... or before until_ns; stops at the first time the trajectory has no pose for.
  void Emit(const spline::CubicTrajectory& trajectory, int64_t until_ns, std::vector<spline::TimedPose>* out);
  /// Every pose emitted so far, again from `trajectory` (after loop corrections).
  std::vector<spline::TimedPose> Again(const spline::CubicTrajectory& trajectory) const;

 private:
  int64_t step_ns_;
  int64_t next_ns_ = 0;    ///< the next pose's time
  int64_t first_ns_ = -1;  ///< the first emitted pose's time (-1: none yet)
  int64_t final_ns_ = 0;
};

}  // namespace clic::estimator
