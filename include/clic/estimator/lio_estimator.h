#pragma once
/// The LiDAR-inertial continuous-time fixed-lag smoother (CLIO with one LiDAR, CLIO2 with more;
/// paper Sec. IV, V-A, V-C1). Fed with plain structs in time order; owns the trajectory, the
/// biases, the marginalization prior and the local map.
///
/// Windows: window w covers [T_w, T_w+1), T_w = t0 + w * eta * dt, and is solved once every
/// LiDAR has delivered its points up to T_w+1 and the IMU has passed it. Its active control
/// points are the knots w*eta .. w*eta + eta + 2 (Eq. 26: eta + k - 1 of them). After the solve,
/// the eta oldest of them and the previous window's bias leave: they are marginalized into a
/// prior on the 3 knots the next window shares and on the current bias.
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <ceres/manifold.h>

#include "clic/common/log.h"
#include "clic/common/types.h"
#include "clic/estimator/options.h"
#include "clic/factor/marginalization.h"
#include "clic/spline/fit.h"

namespace clic::estimator {

/// Accumulated wall time per stage (s) and counters.
struct Timing {
  std::map<std::string, double> stage_s;
  int windows = 0;
  int64_t lidar_factors = 0;
  int64_t imu_factors = 0;
  int64_t solves = 0, solver_iterations = 0, unconverged = 0;
  double Total() const {
    double t = 0.0;
    for (const auto& [name, s] : stage_s) t += s;
    return t;
  }
};

class LioEstimator {
 public:
  LioEstimator(const EstimatorOptions& options, Logger logger);
  ~LioEstimator();

  /// Measurements, in time order per sensor (older or duplicated ones are dropped and counted).
  void AddImu(const ImuSample& s);
  void AddScan(const LidarScan& scan);
  /// Solves every window whose data is complete; returns how many were solved.
  int Process();

  /// IMU poses (world frame, z up) at the output rate that will not change any more, oldest
  /// first; each pose is returned once.
  std::vector<spline::TimedPose> TakeFinalPoses();
  /// At the end of the data: also the poses of the last solved window that are not final.
  std::vector<spline::TimedPose> TakeRemainingPoses();

  /// The state at the end of the last solved window (for prediction past it).
  struct State {
    int64_t t_ns = 0;
    Eigen::Quaterniond q_w_i = Eigen::Quaterniond::Identity();
    Eigen::Vector3d p_w_i = Eigen::Vector3d::Zero();
    Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
    Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
    Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  };
  std::optional<State> LatestState() const;
  /// World points of the keyscans that entered the local map since the last call.
  std::vector<std::vector<Eigen::Vector3d>> TakeNewKeyscans();
  /// The most recent scan with final poses, deskewed into the world frame (each point with the
  /// pose at its own time), and its end time.
  const std::vector<Eigen::Vector3d>& LastScanWorld() const { return last_scan_w_; }
  int64_t LastScanEndNs() const { return last_scan_end_ns_; }

  bool Initialized() const { return trajectory_.has_value(); }
  const spline::CubicTrajectory* Trajectory() const { return trajectory_ ? &*trajectory_ : nullptr; }
  const Timing& Timings() const { return timing_; }
  const lidar::LocalMap& Map() const;
  /// The current biases (of the last solved window).
  Eigen::Vector3d GyroBias() const;
  Eigen::Vector3d AccelBias() const;

 private:
  struct Bias {
    Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
    Eigen::Vector3d accel = Eigen::Vector3d::Zero();
  };
  struct Pending {  ///< a scan waiting for final poses to enter the map
    int lidar;
    int64_t end_ns;
    std::vector<LidarPoint> points;
  };
  struct Window;  // the factors of one window (defined in the .cpp)

  int64_t WindowStart(int64_t w) const { return t0_ + w * window_ns_; }
  bool Ready(int64_t w) const;
  void Solve(int64_t w);
  void ExtendAndInitialize(int64_t w, Window* win);
  void Associate(Window* win) const;
  void Optimize(Window* win, int max_iterations);
  void Marginalize(Window* win);
  void UpdateMap(int64_t final_ns);
  void EmitPoses(int64_t until_ns, std::vector<spline::TimedPose>* out);
  Bias& BiasOf(int64_t w) { return biases_[static_cast<size_t>(w - bias_base_)]; }

  EstimatorOptions o_;
  Logger log_;
  ImuInitializer initializer_;
  std::optional<InitialState> init_;
  std::optional<spline::CubicTrajectory> trajectory_;
  int64_t t0_ = 0, dt_ns_, window_ns_;
  int64_t next_window_ = 0;
  std::deque<ImuSample> imu_;
  std::vector<std::deque<LidarPoint>> features_;  ///< per LiDAR, time-sorted, not yet in a window
  std::vector<int64_t> lidar_end_ns_;             ///< per LiDAR: end of the last scan
  std::deque<Pending> pending_;
  std::deque<Bias> biases_;
  int64_t bias_base_ = 0;
  std::unique_ptr<factor::PriorFactor> prior_;
  std::vector<Eigen::Quaterniond> q_il_;  ///< extrinsics (constant blocks)
  std::vector<Eigen::Vector3d> t_il_;
  double imu_time_offset_ = 0.0;
  std::unique_ptr<lidar::LocalMap> map_;
  std::unique_ptr<ceres::Manifold> so3_;
  int64_t next_output_ns_ = 0;
  int64_t final_ns_ = 0;
  Timing timing_;
  int64_t dropped_imu_ = 0, dropped_scans_ = 0;
  std::vector<std::vector<Eigen::Vector3d>> new_keyscans_;
  std::vector<Eigen::Vector3d> last_scan_w_;
  int64_t last_scan_end_ns_ = 0;
};

}  // namespace clic::estimator
