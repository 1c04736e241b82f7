#pragma once
/// The health checks after each solved window (config section health): a divergence (a state
/// beyond physical bounds, solves failing in a row, the LiDAR's map alignment lost, the IMU alone
/// for too long), the sensors silent in the window, and the last state that passed every check.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "clic/common/log.h"
#include "clic/estimator/options.h"
#include "clic/estimator/timing.h"

namespace clic::estimator {

/// The state at the end of a solved window.
struct WindowState {
  int64_t t_ns = 0;
  Eigen::Quaterniond q_w_i = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_w_i = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  Eigen::Vector2d gravity_tilt = Eigen::Vector2d::Zero();
};

/// A divergence: the window it was detected in, its cause (see Timing::Reset) and the detail.
struct Divergence {
  int64_t t_ns = 0;  ///< end of the window it was detected in
  std::string cause, what;
};

class HealthMonitor {
 public:
  /// What a solved window tells the checks.
  struct WindowReport {
    int64_t begin_ns = 0, end_ns = 0;
    bool solver_failed = false;
    std::string solver_message;
    bool exteroceptive = false;  ///< LiDAR points or visual factors in it
    bool map_empty = true;       ///< the local map had nothing to associate with
    size_t num_points = 0;
    int64_t num_associated = 0;
    bool finite_state = false;   ///< the pose and velocity at its end could be queried and are finite
    WindowState state;           ///< at its end
    /// Per LiDAR: the end of its last scan (min: none yet).
    std::vector<int64_t> lidar_last_ns;
    /// With a camera: the newest image's time on the LiDAR clock (min: none yet).
    std::optional<int64_t> camera_last_ns;
  };

  HealthMonitor(const HealthOptions& options, size_t num_lidars, int64_t window_ns, Logger logger);

  /// The trajectory starts at t0_ns (the IMU alone is counted from there).
  void Start(int64_t t0_ns) { last_extero_ns_ = t0_ns; }
  /// After a window's solve: the silent sensors (logged once, counted in timing), then the checks.
  void Check(const WindowReport& r, Timing* timing);

  const std::optional<Divergence>& Diverged() const { return divergence_; }
  /// The state at the end of the last window that passed every check (nullopt: none yet).
  const std::optional<WindowState>& LastHealthy() const { return healthy_; }
  /// Whether the last window's points found their planes as usual (a scan may enter the map).
  bool AssociationOk() const { return bad_association_s_ == 0.0; }

  /// Windows in a row whose solve failed that make a divergence.
  static constexpr int kMaxFailedSolves = 3;

 private:
  void ReportSilentSensors(const WindowReport& r, Timing* timing);
  /// The share of LiDAR points associated against the usual one: true if it is low
  /// (bad_association_s_ counts how long).
  bool TrackAssociation(const WindowReport& r);
  void Diverge(int64_t t_ns, const std::string& cause, const std::string& what);

  HealthOptions o_;
  int64_t window_ns_;
  Logger log_;
  std::optional<Divergence> divergence_;
  std::optional<WindowState> healthy_;
  int64_t last_extero_ns_ = 0;       ///< end of the last window with LiDAR points or visual factors
  double bad_association_s_ = 0.0;   ///< windows in a row with too few associations (s)
  double usual_association_ = -1.0;  ///< the associated fraction of the windows before (~1 s average; < 0: none yet)
  int failed_solves_ = 0;            ///< windows in a row whose solve failed
  std::vector<int64_t> lidar_silent_since_;  ///< per LiDAR: start of its silence (-1: delivering)
  int64_t camera_silent_since_ = -1;
};

}  // namespace clic::estimator
