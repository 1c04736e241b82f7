#pragma once
/// The estimator's account of a run: wall time per stage, counters, the faults met, the time
/// offsets over time, the loops and the resets (timing.json, time_offsets.csv, loops.csv).
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace clic::estimator {

/// Accumulated wall time per stage (s) and counters.
struct Timing {
  std::map<std::string, double> stage_s;
  int windows = 0;
  int64_t lidar_factors = 0;
  int64_t imu_factors = 0;
  int64_t solves = 0, solver_iterations = 0, unconverged = 0;
  int64_t failed_solves = 0;  ///< solves that ended in FAILURE or with an unusable solution
  int64_t still_windows = 0;  ///< windows held still after the static initialization
  int64_t images = 0, visual_factors = 0, visual_outliers = 0, landmarks_triangulated = 0;
  /// Of the outliers: observations whose landmark could not be projected into their frame at the
  /// start of a solve (behind or beside a fisheye's projectable region; see DropUnprojectable).
  int64_t visual_unprojectable = 0;
  int64_t landmarks_lidar_depth = 0;  ///< of those, with a depth prior from the LiDAR map
  /// imu.adaptive_noise: the IMU factors' sigmas over the white noise, summed over the windows
  /// (mean = sum / windows) and their largest.
  double imu_gyro_scale_sum = 0.0, imu_accel_scale_sum = 0.0, imu_gyro_scale_max = 1.0, imu_accel_scale_max = 1.0;
  int64_t landmarks_persistent = 0;   ///< far landmarks kept past their anchor (visual.persistent_min_depth)
  int64_t persistent_observations = 0;
  /// The visual front end ran on its own thread: its time overlaps the others' (not in the wall time).
  bool frontend_thread = false;
  /// estimator.opt_time_offset: the time offsets after each window (window end, t_I, t_C; s) and
  /// whether they were estimated in it (after estimator.time_offset_delay_s).
  struct TimeOffsets {
    int64_t t_ns;
    double imu, camera;
    bool estimated;
  };
  std::vector<TimeOffsets> time_offsets;
  /// estimator.time_offset_rerun (Session): the data time (s from the first message) at which the
  /// run started again with the settled offsets, and the windows the first run had solved.
  std::optional<double> restart_data_s;
  int first_run_windows = 0;
  /// loop.enable: every accepted loop, and how many candidates were verified, refused, and found
  /// to need no correction (loop.min_correction_m).
  struct Loop {
    int64_t t_ns = 0;                      ///< end of the window after which it was applied
    int64_t current_ns = 0, match_ns = 0;  ///< the two keyscans' times
    Eigen::Vector3d p_current = Eigen::Vector3d::Zero(), p_match = Eigen::Vector3d::Zero();  ///< corrected
    double rms = 0.0, inlier_ratio = 0.0;  ///< ICP fitness
    double correction_m = 0.0, correction_rad = 0.0;  ///< of the current keyscan's pose
    double icp_s = 0.0, graph_s = 0.0, spline_s = 0.0, apply_s = 0.0;
    double wall_s = 0.0;          ///< from the start of the verification to its application
    int windows_meanwhile = 0;    ///< windows the odometry solved meanwhile
  };
  std::vector<Loop> loops;
  int64_t loop_candidates = 0, loop_refusals = 0, loop_within_noise = 0;
  /// Faults met (each reported once in the log; counted here): IMU gaps beyond
  /// health.max_imu_gap_s, windows a LiDAR or the camera was silent in, scans and images dropped
  /// for a clock far off the IMU's.
  int64_t imu_gaps = 0, lidar_silent_windows = 0, camera_silent_windows = 0, clock_skew_drops = 0;
  /// Moving objects (map.dynamic): keyscan points kept out of the local map as they lay in space
  /// recent views saw through, map points taken out as a view saw through them, and the windows'
  /// points refused a plane for the same reason.
  int64_t dynamic_held_back = 0, dynamic_removed = 0, dynamic_window_points = 0;
  /// Windows whose LiDAR left a translation direction unconstrained (DegeneracyMonitor), and
  /// their spans: from the first window's begin to the last one's end, the weakest direction
  /// (world frame, as first seen) and the smallest information ratio met.
  int64_t degenerate_windows = 0;
  double min_translation_ratio = 1.0;  ///< the smallest ratio of any judged window (1: none judged)
  struct DegenerateSpan {
    int64_t begin_ns = 0, end_ns = 0;
    Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
    double min_ratio = 1.0;
  };
  std::vector<DegenerateSpan> degenerate_spans;
  /// Session: every time the run started over (a divergence, or time going back).
  struct Reset {
    int64_t t_ns = 0;   ///< stamp of the message that triggered it (or the diverged window's end)
    std::string cause;  ///< "velocity", "bias", "nonfinite", "solver", "association", "imu-only", "time-jump"
    std::string what;   ///< the log line's detail
    bool seeded = false;  ///< re-initialized from the last healthy state (else a static initialization)
  };
  std::vector<Reset> resets;
  double Total() const {
    double t = 0.0;
    for (const auto& [name, s] : stage_s) t += s;
    return t;
  }
};

}  // namespace clic::estimator
