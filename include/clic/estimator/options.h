#pragma once
/// Options of the estimator (CLIO / CLIO2, and CLIC / CLIC2 with a camera): one struct per config
/// section, each declared once as a list of options (common/option_table.h) from which its
/// loader, the effective config and docs/configuration.md come.
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "clic/common/option_table.h"
#include "clic/estimator/imu_initializer.h"
#include "clic/factor/loss.h"
#include "clic/lidar/feature_extractor.h"
#include "clic/lidar/local_map.h"
#include "clic/loop/loop_detector.h"
#include "clic/visual/camera_model.h"
#include "clic/visual/feature_tracker.h"
#include "clic/visual/keyframe_window.h"

namespace clic::estimator {

/// Config section imu. The noise densities are continuous (per sqrt(Hz)); rate_hz turns them into
/// per-sample sigmas. adaptive_noise: the white noise is only part of what an IMU factor
/// disagrees by; the rest is the motion a spline of the knot spacing cannot follow (ImuResidualNoise).
#define CLIC_IMU_OPTIONS(X)                                                                            \
  X(req, double, gyro_noise, 1e-3, "rad/s/sqrt(Hz)", x > 0, "gyro white-noise density")              \
  X(req, double, accel_noise, 1e-2, "m/s^2/sqrt(Hz)", x > 0, "accelerometer white-noise density")    \
  X(req, double, gyro_walk, 1e-5, "rad/s^2/sqrt(Hz)", x > 0, "gyro bias random walk")                \
  X(req, double, accel_walk, 1e-4, "m/s^3/sqrt(Hz)", x > 0, "accelerometer bias random walk")        \
  X(req, double, rate_hz, 200.0, "Hz", x > 0, "nominal IMU rate")                                    \
  X(opt, double, gravity, 9.81, "m/s^2", x > 0, "gravity magnitude (the world frame has z up)")      \
  X(opt, double, time_offset, 0.0, "s", true, "t_I: a sample stamped t was measured at t + t_I on the LiDAR clock (the start value when estimated)") \
  X(opt, double, max_gyro, 34.9, "rad/s", x > 0, "full scale: a sample with a component at or beyond it is saturated and dropped (2000 deg/s)") \
  X(opt, double, max_accel, 156.9, "m/s^2", x > 0, "... (16 g)")                                     \
  X(opt, bool, adaptive_noise, true, "", true, "the IMU factors' noise from their residuals: what the spline cannot follow") \
  X(opt, double, adaptive_noise_memory_s, 1.0, "s", x > 0, "... averaged over this much data ...")   \
  X(opt, double, max_noise_scale, 50.0, "", x >= 1, "... at most this times the white noise")

struct ImuOptions {
  CLIC_IMU_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_IMU_OPTIONS)
};

/// Config sequence lidars (one entry per LiDAR; the ROS shell reads its topic and stamps).
#define CLIC_LIDAR_SENSOR_OPTIONS(X) \
  X(req, Eigen::Isometry3d, T_imu_lidar, Eigen::Isometry3d::Identity(), "", true, "the LiDAR in the IMU frame (LiDAR -> IMU)")

struct LidarSensorOptions {
  CLIC_LIDAR_SENSOR_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_LIDAR_SENSOR_OPTIONS)
};

/// Config section visual: triangulation, the reprojection factors and the landmarks of CLIC.
/// lidar_depth_sigma: the monocular camera alone does not fix the scale of what it triangulates;
/// where the LiDAR sees only the ground (the open field) the map's depth ties the ground features
/// to it. persistent_min_depth: beyond the LiDAR's range far objects are the only reference of the
/// yaw, and a keyframe window sees each for only its span.
#define CLIC_VISUAL_OPTIONS(X)                                                                         \
  X(opt, int, min_observations, 3, "", x >= 2, "a landmark is triangulated from this many observations ...") \
  X(opt, double, min_triangulation_angle_deg, 1.0, "deg", x >= 0, "... whose rays span at least this angle ...") \
  X(opt, double, max_reprojection_px, 3.0, "px", x > 0, "... every one within this of its projection ...") \
  X(opt, double, min_depth, 0.3, "m", x > 0, "... at an anchor depth of at least this ...")          \
  X(opt, double, max_depth, 150.0, "m", x > 0, "... and at most this")                               \
  X(opt, double, sigma_px, 1.5, "px", x > 0, "pixel noise of an observation")                         \
  X(opt, double, track_drift_px, 0.0, "px/sqrt(s)", x >= 0, "KLT drift: an observation t s after its anchor's has sqrt(sigma_px^2 + track_drift_px^2 t) of noise (0: sigma_px for all)") \
  X(opt, clic::factor::LossOptions, loss, (clic::factor::LossOptions{"huber", 2.0}), "", true, "robust loss of the reprojection residuals") \
  X(opt, double, outlier_px, 4.0, "px", x > 0, "after each window an observation farther than this from its projection is an outlier") \
  X(opt, bool, marginalize_landmarks, true, "", true, "the oldest keyframe's landmarks go into the prior (false: re-anchored in their next observation)") \
  X(opt, double, lidar_depth_sigma, 0.0, "m", x >= 0, "a new landmark on a plane of the LiDAR map takes its depth as a prior, with this noise along the normal (0: off)") \
  X(opt, double, persistent_min_depth, 0.0, "m", x >= 0, "far landmarks (at least this far) outlive their anchor keyframe while tracked (0: off)") \
  X(opt, int, max_persistent, 64, "", x >= 0, "... at most this many at once")

struct VisualOptions {
  CLIC_VISUAL_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_VISUAL_OPTIONS)
};

/// Config section camera: the camera of CLIC / CLIC2 (paper Sec. V-B). frontend_thread: the
/// results are the same as tracking in line. lookahead_s: meanwhile the front end's thread tracks
/// the next window's images instead of waiting for the solve; it delays a window's odometry by as
/// much (live), not its result.
#define CLIC_CAMERA_OPTIONS(X)                                                                         \
  X(req, std::string, model, "", "", (OneOf(x, "pinhole-radtan", "pinhole", "mei", "equidistant")), "camera model") \
  X(req, int, width, 0, "px", x > 0, "image width")                                                    \
  X(req, int, height, 0, "px", x > 0, "image height")                                                  \
  X(req, clic::Doubles, intrinsics, {}, "", !x.empty(), "the model's intrinsics: pinhole-radtan [fx fy cx cy k1 k2 p1 p2], pinhole [fx fy cx cy], mei [xi k1 k2 p1 p2 gamma1 gamma2 u0 v0], equidistant [fx fy cx cy k1 k2 k3 k4]") \
  X(req, Eigen::Isometry3d, T_imu_cam, Eigen::Isometry3d::Identity(), "", true, "the camera in the IMU frame (camera -> IMU)") \
  X(opt, double, time_offset, 0.0, "s", true, "t_C: an image stamped t was exposed at t + t_C on the LiDAR clock (the start value when estimated)") \
  X(opt, double, time_offset_search_s, 0.05, "s", x >= 0.002 && x <= 0.5, "estimator.opt_time_offset: t_C is first aligned by rotation within this of time_offset") \
  X(opt, bool, frontend_thread, true, "", true, "track images on a thread of their own (the second core)") \
  X(opt, double, lookahead_s, 0.1, "s", x >= 0 && x <= 1, "a window is solved once images this far past its end are in") \
  X(opt, double, mask_radius, 0.0, "px", x >= 0, "pixels farther than this from the principal point are outside the image (fisheye; 0: none)")

struct CameraOptions {
  CLIC_CAMERA_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_CAMERA_OPTIONS)
  visual::CameraParams Params() const { return {model, width, height, intrinsics}; }
  visual::TrackerOptions tracker;      ///< config section tracker
  visual::KeyframeOptions keyframes;   ///< config section visual
  VisualOptions visual;                ///< config section visual
};

/// Config section solver. initial_trust_region_radius: the window starts near its optimum (new
/// knots from the IMU), where Ceres' default (1e4) makes the first steps crawl: measured 3.6 -> 0.8
/// iterations per solve, same accuracy.
#define CLIC_SOLVER_OPTIONS(X)                                                                         \
  X(opt, int, max_iterations, 6, "", x >= 1, "Levenberg-Marquardt iterations per solve")             \
  X(opt, int, association_rounds, 2, "", x >= 1, "associate and solve this many times per window (paper: 2)") \
  X(opt, std::string, linear_solver, "dense_normal_cholesky", "", (OneOf(x, "dense_normal_cholesky", "dense_qr", "dense_schur", "sparse_normal_cholesky")), "Ceres' linear solver") \
  X(opt, int, threads, 1, "", x >= 1, "solver threads (1: the single estimator thread of the benchmarks)") \
  X(opt, double, initial_trust_region_radius, 1e8, "", x > 0, "Levenberg-Marquardt's initial trust region: large = little damping at first") \
  X(opt, double, function_tolerance, 1e-6, "", x >= 0 && x < 1, "a solve stops once an iteration lowers the cost by less than this fraction")

struct SolverOptions {
  CLIC_SOLVER_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_SOLVER_OPTIONS)
};

/// Config section health: faults and divergence, what the estimator tolerates and when it starts
/// over (docs/method.md). The association test's second condition keeps a sparse LiDAR whose scans
/// always find few planes (a VLP-16 standing on an open field: 8.7 %) from being taken for a lost
/// one. seed_max_age_s: older than that, a new estimator starts from a static initialization in a
/// new segment (trajectory_<n>.tum, map_<n>.pcd: a new world frame).
#define CLIC_HEALTH_OPTIONS(X)                                                                         \
  X(opt, double, max_velocity, 30.0, "m/s", x > 0, "a window's speed beyond this is a divergence")   \
  X(opt, double, max_gyro_bias, 0.5, "rad/s", x > 0, "... a gyro bias beyond this ...")              \
  X(opt, double, max_accel_bias, 3.0, "m/s^2", x > 0, "... an accelerometer bias beyond this")      \
  X(opt, double, min_association_ratio, 0.1, "", x >= 0 && x <= 1, "lost map alignment: fewer than this fraction of a window's points found a plane ...") \
  X(opt, double, association_drop, 0.5, "", x >= 0 && x <= 1, "... and fewer than this times the usual fraction (the windows before, ~1 s) ...") \
  X(opt, int, min_points, 100, "", x >= 1, "... in windows of at least this many points ...")       \
  X(opt, double, max_bad_association_s, 0.5, "s", x > 0, "... for this long in a row")              \
  X(opt, double, max_imu_only_s, 3.0, "s", x > 0, "windows go on with the IMU alone for at most this long (more than estimator.lidar_wait_s)") \
  X(opt, double, max_clock_skew_s, 1.0, "s", x > 0, "a scan or image this far off the newest IMU stamp at arrival comes from another clock: dropped") \
  X(opt, double, max_imu_gap_s, 0.1, "s", x > 0, "an IMU gap longer than this is reported")        \
  X(opt, double, time_jump_back_s, 1.0, "s", x > 0, "a stamp this far before its sensor's previous one: time went back, the run starts over") \
  X(opt, double, seed_max_age_s, 2.0, "s", x >= 0, "after a divergence, start from the last healthy state if it is at most this old (0: never)") \
  X(opt, double, degenerate_ratio, 0.02, "", x >= 0 && x < 1, "a window whose LiDAR's weakest translation direction has less than this share of the strongest one's information is degenerate along it: reported (0: not analysed)")

struct HealthOptions {
  CLIC_HEALTH_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_HEALTH_OPTIONS)
};

/// Config section estimator. The time offsets (paper Sec. V-C2): t_I and t_C become states once
/// time_offset_delay_s has passed since the first motion (standing still they are not observable:
/// held, they do not wander) and move at most time_offset_max_step_s per window (a window whose
/// estimate moved farther is solved again with it held at that step); they are in the prior from
/// the start. The walks: the prior forgets what older windows said of them at this rate (larger:
/// faster from a far start, noisier once there). The second run: once the offsets have settled,
/// the run starts again from its first message with them (Session), if one moved by more than
/// time_offset_rerun_min_change_s and it settled within time_offset_rerun_max_s of data.
#define CLIC_ESTIMATOR_OPTIONS(X)                                                                      \
  X(opt, double, knot_dt, 0.03, "s", x > 0, "knot spacing of the trajectory")                        \
  X(opt, int, eta, 4, "knots", x >= 1, "the window is eta knot spacings long")                       \
  X(opt, double, point_sigma, 0.05, "m", x > 0, "noise of a LiDAR point along the plane normal")     \
  X(opt, clic::factor::LossOptions, lidar_loss, (clic::factor::LossOptions{"huber", 3.0}), "", true, "robust loss of the point-to-plane residuals") \
  X(opt, double, init_velocity_sigma, 0.1, "m/s", x > 0, "weight of the velocity factor that initializes new control points") \
  X(opt, double, gravity_tilt_sigma, 0.02, "rad", x >= 0, "prior of the gravity's tilt from the static initialization's (0: gravity held along -z, the paper's)") \
  X(opt, double, smoothing_lag_s, 1.0, "s", x >= 0 && x <= 10, "fixed-lag smoothing: marginalized knots within this lag follow the window's update; poses are final this much later") \
  X(opt, double, output_rate_hz, 100.0, "Hz", x > 0, "poses written to trajectory.tum")              \
  X(opt, int, max_points_per_window, 1200, "", x >= 1, "at most this many LiDAR points enter a window (evenly subsampled in time beyond it)") \
  X(opt, double, lidar_wait_s, 0.5, "s", x >= 0, "a window waits at most this long (IMU time past its end) for a late or silent LiDAR") \
  X(opt, bool, opt_time_offset, false, "", true, "online temporal calibration of t_I and t_C")      \
  X(opt, bool, degenerate_remap, true, "", true, "in a window degenerate along one direction (health.degenerate_ratio), the planes nearly parallel to it lose their normal's component along it: the LiDAR leaves that direction to the IMU, the camera, the prior and the structure that faces it") \
  X(opt, double, time_offset_delay_s, 1.0, "s", x >= 0, "... from this long after the first motion on") \
  X(opt, double, time_offset_max_step_s, 0.003, "s", x > 0, "... moving at most this much per window") \
  X(opt, double, imu_time_offset_walk, 3e-4, "s/sqrt(s)", x >= 0, "random walk of t_I until it has settled ...") \
  X(opt, double, imu_time_offset_settled_walk, 1e-4, "s/sqrt(s)", x >= 0, "... once settled, and in the second run") \
  X(opt, double, camera_time_offset_walk, 1e-4, "s/sqrt(s)", x >= 0, "random walk of t_C")          \
  X(opt, double, time_offset_prior_sigma_s, 0.0, "s", x >= 0, "a prior on t_I and t_C at their start values (0: none; the second run's is 0.5 ms)") \
  X(opt, bool, time_offset_rerun, true, "", true, "once the offsets settle, run again from the first message with them") \
  X(opt, double, time_offset_rerun_max_s, 30.0, "s", x >= 0, "... if they settled within this much data (the messages are kept until then) ...") \
  X(opt, double, time_offset_rerun_min_change_s, 1e-3, "s", x >= 0, "... and one moved by more than this")

struct EstimatorOptions {
  CLIC_ESTIMATOR_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_ESTIMATOR_OPTIONS)
  loop::LoopOptions loop;                 ///< config section loop
  HealthOptions health;                   ///< health
  ImuOptions imu;                         ///< imu
  InitializerOptions init;                ///< init
  std::vector<LidarSensorOptions> lidars;  ///< lidars
  lidar::FeatureOptions features;         ///< features
  lidar::LocalMapOptions map;             ///< map
  SolverOptions solver;                   ///< solver
  std::optional<CameraOptions> camera;    ///< camera, tracker, visual (CLIC; none for CLIO)
};

}  // namespace clic::estimator
