#pragma once
/// Options of the estimator (CLIO / CLIO2, and CLIC / CLIC2 with a camera), one struct per module with in-class
/// defaults; config/<dataset>/<setup>.yaml documents each key.
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "clic/estimator/imu_initializer.h"
#include "clic/factor/loss.h"
#include "clic/lidar/feature_extractor.h"
#include "clic/lidar/local_map.h"
#include "clic/loop/loop_detector.h"
#include "clic/visual/camera_model.h"
#include "clic/visual/feature_tracker.h"
#include "clic/visual/keyframe_window.h"

namespace clic::estimator {

struct ImuOptions {
  /// Continuous-time noise densities: rad/s/sqrt(Hz), m/s^2/sqrt(Hz), and their random walks.
  double gyro_noise = 1e-3;
  double accel_noise = 1e-2;
  double gyro_walk = 1e-5;
  double accel_walk = 1e-4;
  /// Nominal IMU rate (Hz): turns the densities into per-sample sigmas.
  double rate_hz = 200.0;
  /// Gravity magnitude (m/s^2); the world frame has z up.
  double gravity = 9.81;
  /// t_I (s): an IMU sample stamped t was measured at t + t_I on the LiDAR's clock (the start value
  /// when estimator.opt_time_offset estimates it).
  double time_offset = 0.0;
  /// Full scale of the sensor (rad/s, m/s^2): a sample with a component at or beyond it is
  /// saturated (clipped by the sensor) and dropped. Defaults: 2000 deg/s and 16 g.
  double max_gyro = 34.9;
  double max_accel = 156.9;
  /// The IMU factors' noise from their residuals (estimator::ImuResidualNoise): the white noise
  /// above, or more where the residuals show more (what the spline cannot follow), averaged over
  /// about adaptive_noise_memory_s and at most max_noise_scale times the white noise.
  bool adaptive_noise = true;
  double adaptive_noise_memory_s = 1.0;
  double max_noise_scale = 50.0;
};

struct LidarSensorOptions {
  /// The LiDAR in the IMU frame (LiDAR coordinates -> IMU coordinates).
  Eigen::Isometry3d T_imu_lidar = Eigen::Isometry3d::Identity();
};

/// The camera of CLIC / CLIC2 (paper Sec. V-B).
struct CameraOptions {
  visual::CameraParams params;
  /// The camera in the IMU frame (camera coordinates -> IMU coordinates).
  Eigen::Isometry3d T_imu_cam = Eigen::Isometry3d::Identity();
  /// t_C (s): an image stamped t was exposed at t + t_C on the estimator's clock.
  double time_offset = 0.0;
  /// estimator.opt_time_offset: t_C is first aligned by rotation within +- this (s) of
  /// time_offset (visual::AlignCameraTime), then estimated by the smoother.
  double time_offset_search_s = 0.05;
  /// Track images on a thread of their own (the second core): AddImage queues an image and a
  /// window waits only for the frames it needs. The results are the same as tracking in line.
  bool frontend_thread = true;
  /// A window is solved once images this far past its end are in (s; unless the camera is
  /// silent): meanwhile the front end's thread tracks the next window's images instead of waiting
  /// for the solve. It delays a window's odometry by as much (live), not its result.
  double lookahead_s = 0.1;
  visual::TrackerOptions tracker;
  visual::KeyframeOptions keyframes;
  /// Triangulation: observations needed, the smallest angle between two of the rays (deg), the
  /// largest reprojection error of any observation (px) and the anchor depth range (m).
  int min_observations = 3;
  double min_triangulation_angle_deg = 1.0;
  double max_reprojection_px = 3.0;
  double min_depth = 0.3;
  double max_depth = 150.0;
  /// Pixel noise of an observation and the robust loss of the reprojection residuals (in sigmas).
  double sigma_px = 1.5;
  /// KLT drift: an observation made t seconds after its anchor's has a noise of
  /// sqrt(sigma_px^2 + track_drift_px^2 t) px (0: sigma_px for all).
  double track_drift_px = 0.0;
  factor::LossOptions loss{"huber", 2.0};
  /// After each window an observation farther than this from its projection is an outlier (px).
  double outlier_px = 4.0;
  /// The oldest keyframe's landmarks go into the prior (paper Sec. IV-D); false: they are re-anchored
  /// in their next observation instead and no visual information enters the prior.
  bool marginalize_landmarks = true;
  /// Depth from the LiDAR map: a newly triangulated landmark whose anchor ray meets a plane of the
  /// local map near the triangulated point takes that distance as a prior on its inverse distance,
  /// with this noise along the plane's normal (m). The monocular camera alone does not fix the
  /// scale of what it triangulates; where the LiDAR sees only the ground (the open field) this ties
  /// the ground features to it. 0: off (the paper's triangulation alone).
  double lidar_depth_sigma = 0.0;
  /// Far landmarks outlive their anchor keyframe: when it is marginalized, a landmark at least this
  /// far (m) that is still tracked stays a state (its inverse distance, in the prior, the anchor
  /// pose held) and every later frame that tracks it observes it, until it is lost. Beyond the
  /// LiDAR's range those objects are the only reference of the yaw, and a keyframe window sees each
  /// for only its span. 0: off (the paper: landmarks leave with their anchor keyframe).
  double persistent_min_depth = 0.0;
  /// At most this many such landmarks at once (each adds a state to the prior).
  int max_persistent = 64;
};

struct SolverOptions {
  /// Levenberg-Marquardt iterations per solve.
  int max_iterations = 6;
  /// Associate, solve; re-associate, solve again ... this many times per window (paper: 2).
  int association_rounds = 2;
  /// "dense_normal_cholesky", "dense_qr", "dense_schur" or "sparse_normal_cholesky" (SuiteSparse).
  std::string linear_solver = "dense_normal_cholesky";
  /// Solver threads (1: the single estimator thread of the benchmarks).
  int threads = 1;
  /// Levenberg-Marquardt's initial trust region: large = little damping at first. The window
  /// starts near its optimum (new knots from the IMU), where Ceres' default (1e4) makes the
  /// first steps crawl: measured 3.6 -> 0.8 iterations per solve, same accuracy.
  double initial_trust_region_radius = 1e8;
  /// A solve stops once an iteration lowers the cost by less than this fraction (Ceres' default).
  double function_tolerance = 1e-6;
};

/// Faults and divergence (health.*): what the estimator tolerates and when it starts over. See
/// README "Faults, divergence and resets".
struct HealthOptions {
  /// A window's state beyond these is diverged (m/s, rad/s, m/s^2): no platform of the datasets
  /// comes near them; the biases of a MEMS IMU stay well inside.
  double max_velocity = 30.0;
  double max_gyro_bias = 0.5;
  double max_accel_bias = 3.0;
  /// Lost map alignment: windows with at least min_points LiDAR points of which fewer than this
  /// fraction found a plane in the local map, and fewer than association_drop times the usual
  /// fraction (that of the windows before, averaged over about a second), max_bad_association_s in
  /// a row. The second condition keeps a sparse LiDAR whose scans always find few planes (a
  /// VLP-16 standing on an open field: 8.7 %) from being taken for a lost one.
  double min_association_ratio = 0.1;
  double association_drop = 0.5;
  int min_points = 100;
  double max_bad_association_s = 0.5;
  /// Windows go on with the IMU alone (a LiDAR dropout without a camera) for at most this long
  /// (s); beyond it the estimate is not trusted any more: diverged.
  double max_imu_only_s = 3.0;
  /// A scan or image that arrives (its stamp against the newest IMU stamp) this far off (s) comes
  /// from a clock that is not the IMU's: dropped and reported.
  double max_clock_skew_s = 1.0;
  /// Reported: an IMU gap longer than this (s).
  double max_imu_gap_s = 0.1;
  /// A sensor's stamp this far (s) before its previous one: time went back (a looping bag); the
  /// run starts over (Session). Smaller steps back are out-of-order messages, dropped.
  double time_jump_back_s = 1.0;
  /// On divergence the Session starts a new estimator, from the last healthy state if it is at
  /// most seed_max_age_s old (propagated with the IMU), else from a static initialization in a new
  /// segment (trajectory_<n>.tum, map_<n>.pcd: a new world frame). 0: never seeded.
  double seed_max_age_s = 2.0;
};

struct EstimatorOptions {
  /// Knot spacing of the trajectory (s) and the window length in knots: the window is eta * dt.
  double knot_dt = 0.03;
  int eta = 4;
  /// Noise of a LiDAR point along the plane normal (m) and the robust loss (in sigmas).
  double point_sigma = 0.05;
  factor::LossOptions lidar_loss{"huber", 3.0};
  /// Weight of the velocity factor that initializes new control points (m/s).
  double init_velocity_sigma = 0.1;
  /// Gravity direction in the world frame estimated with the trajectory: prior of its tilt from
  /// the static initialization's (rad; 0: gravity held along -z, the paper's). A static period
  /// cannot tell an accelerometer bias across gravity from a tilt; the LiDAR map keeps that tilt.
  double gravity_tilt_sigma = 0.02;
  /// Fixed-lag smoothing of the output: after each window the control points marginalized within
  /// this lag (s) follow the window's update through their Gauss-Newton conditional, and poses are
  /// final (written) this much later. 0: knots are final once marginalized.
  double smoothing_lag_s = 1.0;
  /// Poses written to trajectory.tum (Hz).
  double output_rate_hz = 100.0;
  /// At most this many LiDAR points enter one window (evenly subsampled in time beyond it).
  int max_points_per_window = 1200;
  /// A window waits at most this long (IMU time past its end) for a late or silent LiDAR (s).
  double lidar_wait_s = 0.5;
  /// Online temporal calibration (paper Sec. V-C2): the time offsets of the IMU (t_I) and the
  /// camera (t_C) against the LiDAR (the time base) become states of the smoother once this long
  /// (s) has passed since the first motion after the initialization (standing still they are not
  /// observable: held, they do not wander), and move at most max_step (s) per window (a window
  /// whose estimate moved farther is solved again with it held at that step). They are in the
  /// prior from the start (held in the solves until then), so that the prior knows how the
  /// control points move with them. With the camera, t_C is first aligned by rotation (see
  /// camera.time_offset_search_s).
  bool opt_time_offset = false;
  double time_offset_delay_s = 1.0;
  double time_offset_max_step_s = 0.003;
  /// Random walks of t_I and t_C (s/sqrt(s)): the prior forgets what it knew of them at this rate
  /// (what older windows said, linearized where the estimate was then, fades instead of holding
  /// the estimate there). Larger: faster from a far start, noisier once there.
  double imu_time_offset_walk = 3e-4;
  double camera_time_offset_walk = 1e-4;
  /// t_I's walk once the offsets have settled, and in the second run that starts from them: near
  /// the truth there is no stale linearization to forget, and the larger walk only lets the
  /// estimate follow each window's noise.
  double imu_time_offset_settled_walk = 1e-4;
  /// A prior on t_I and t_C at their start values (s; 0: none): the second run's, from offsets the
  /// first has settled (Session), so that its first windows of weak motion do not move them.
  double time_offset_prior_sigma_s = 0.0;
  /// Once the offsets have settled (TimeOffsetsSettled), the run starts again from its first
  /// message with them as the configured offsets (Session), so that the trajectory and the map
  /// of the first seconds, estimated with the wrong ones, are not kept: only if an offset moved by
  /// more than rerun_min_change (s) and it settled within rerun_max (s of data; the messages are
  /// kept until then).
  bool time_offset_rerun = true;
  double time_offset_rerun_max_s = 30.0;
  double time_offset_rerun_min_change_s = 1e-3;
  /// Loop closure (loop.*; off by default, as in the paper's configs).
  loop::LoopOptions loop;
  HealthOptions health;
  ImuOptions imu;
  InitializerOptions init;
  std::vector<LidarSensorOptions> lidars;
  lidar::FeatureOptions features;
  lidar::LocalMapOptions map;
  SolverOptions solver;
  /// CLIC: the camera; none for CLIO.
  std::optional<CameraOptions> camera;
};

}  // namespace clic::estimator
