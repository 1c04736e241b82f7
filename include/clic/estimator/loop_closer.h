#pragma once
/// Loop closure in the estimator (loop.enable): records the keyscans, finds a candidate for the
/// newest one, and verifies and corrects it (loop::CloseLoop) on copies of the keyscans and the
/// spline, on a thread of its own (loop.async) or in line, for the estimator to apply.
#include <chrono>
#include <cstdint>
#include <future>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "clic/loop/loop_closure.h"
#include "clic/spline/trajectory.h"

namespace clic::estimator {

class LoopCloser {
 public:
  explicit LoopCloser(const loop::LoopOptions& options) : o_(options) {}

  /// A keyscan that entered the local map: its end time, the IMU pose then, its world points.
  void AddKeyscan(int64_t t_ns, const Eigen::Isometry3d& T_w_i, const std::vector<Eigen::Vector3d>& points_w);
  const std::vector<loop::Keyscan>& Keyscans() const { return keyscans_; }
  /// Every keyscan's time and IMU pose, as corrected so far (oldest first).
  std::vector<std::pair<int64_t, Eigen::Isometry3d>> KeyscanPoses() const;

  /// Starts verifying a candidate for the newest keyscan, if there is one and none was tried
  /// within loop.min_interval_s (windows: the windows solved so far). True if started.
  bool Start(int64_t now_ns, const spline::CubicTrajectory& trajectory, int64_t windows);
  bool Busy() const { return job_.has_value(); }
  /// A finished verification, with when it started (wall time, windows solved).
  struct Finished {
    loop::LoopCorrection correction;
    std::chrono::steady_clock::time_point wall_start;
    int64_t windows_at_start = 0;
  };
  /// The verification in progress if it has finished (a deferred one runs now), else nullopt.
  std::optional<Finished> Poll();
  /// Waits for the verification in progress.
  void Wait() {
    if (job_) job_->result.wait();
  }
  /// An accepted correction applied to the keyscans: the pose graph's nodes, and every later one
  /// by the current keyscan's correction.
  void Correct(const loop::LoopCorrection& c);

 private:
  struct Job {
    std::future<loop::LoopCorrection> result;
    std::chrono::steady_clock::time_point wall_start;
    int64_t windows_at_start = 0;
  };
  loop::LoopOptions o_;
  std::vector<loop::Keyscan> keyscans_;
  double path_m_ = 0.0;
  std::optional<Job> job_;
  std::optional<int64_t> tried_ns_;  ///< when a candidate was last verified
};

}  // namespace clic::estimator
