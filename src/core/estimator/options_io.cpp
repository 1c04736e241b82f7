#include "clic/estimator/options_io.h"

namespace clic::estimator {
namespace {

/// KEY.type and KEY.scale of a robust loss, checked by building it once.
void LoadLoss(const Config& c, const std::string& key, factor::LossOptions* o) {
  o->type = c.Get(key + ".type", o->type);
  o->scale = c.Get(key + ".scale", o->scale);
  ceres::LossFunction* loss = nullptr;
  std::string error;
  if (!factor::MakeLoss(*o, &loss, &error)) throw ConfigError("config " + c.Source() + ": " + key + ": " + error);
  delete loss;
}

void LoadImu(const Config& c, ImuOptions* o) {
  o->gyro_noise = c.Require<double>("imu.gyro_noise");
  o->accel_noise = c.Require<double>("imu.accel_noise");
  o->gyro_walk = c.Require<double>("imu.gyro_walk");
  o->accel_walk = c.Require<double>("imu.accel_walk");
  o->rate_hz = c.Require<double>("imu.rate_hz");
  o->gravity = c.Get("imu.gravity", o->gravity);
  o->time_offset = c.Get("imu.time_offset", o->time_offset);
  o->max_gyro = c.Get("imu.max_gyro", o->max_gyro);
  o->max_accel = c.Get("imu.max_accel", o->max_accel);
  o->adaptive_noise = c.Get("imu.adaptive_noise", o->adaptive_noise);
  o->adaptive_noise_memory_s = c.Get("imu.adaptive_noise_memory_s", o->adaptive_noise_memory_s);
  o->max_noise_scale = c.Get("imu.max_noise_scale", o->max_noise_scale);
  if (!(o->adaptive_noise_memory_s > 0.0) || !(o->max_noise_scale >= 1.0)) {
    throw ConfigError("config " + c.Source() + ": imu.adaptive_noise_memory_s must be > 0 and imu.max_noise_scale >= 1");
  }
  if (!(o->max_gyro > 0.0) || !(o->max_accel > 0.0)) {
    throw ConfigError("config " + c.Source() + ": imu.max_gyro and imu.max_accel must be > 0");
  }
}

void LoadInit(const Config& c, InitializerOptions* o, double gravity) {
  o->window_s = c.Get("init.window_s", o->window_s);
  o->max_gyro_std = c.Get("init.max_gyro_std", o->max_gyro_std);
  o->max_accel_std = c.Get("init.max_accel_std", o->max_accel_std);
  o->max_gyro_mean = c.Get("init.max_gyro_mean", o->max_gyro_mean);
  o->max_gravity_error = c.Get("init.max_gravity_error", o->max_gravity_error);
  o->motion_sigmas = c.Get("init.motion_sigmas", o->motion_sigmas);
  if (!(o->motion_sigmas >= 0.0)) throw ConfigError("config " + c.Source() + ": init.motion_sigmas must be >= 0");
  o->gravity = gravity;
}

void LoadFeatures(const Config& c, lidar::FeatureOptions* o) {
  o->min_range = c.Get("features.min_range", o->min_range);
  o->max_range = c.Get("features.max_range", o->max_range);
  o->neighbors = c.Get("features.neighbors", o->neighbors);
  o->planar_threshold = c.Get("features.planar_threshold", o->planar_threshold);
  o->sectors = c.Get("features.sectors", o->sectors);
  o->max_per_sector = c.Get("features.max_per_sector", o->max_per_sector);
  o->max_column_gap = c.Get("features.max_column_gap", o->max_column_gap);
  o->depth_jump = c.Get("features.depth_jump", o->depth_jump);
  o->reject_unreliable = c.Get("features.reject_unreliable", o->reject_unreliable);
  o->max_incidence_deg = c.Get("features.max_incidence_deg", o->max_incidence_deg);
  o->voxel = c.Get("features.voxel", o->voxel);
}

void LoadMap(const Config& c, lidar::LocalMapOptions* o) {
  o->voxel = c.Get("map.voxel", o->voxel);
  o->max_points_per_voxel = c.Get("map.max_points_per_voxel", o->max_points_per_voxel);
  o->min_spacing = c.Get("map.min_spacing", o->min_spacing);
  o->radius = c.Get("map.radius", o->radius);
  o->keyscan_distance = c.Get("map.keyscan_distance", o->keyscan_distance);
  o->keyscan_angle_deg = c.Get("map.keyscan_angle_deg", o->keyscan_angle_deg);
  o->keyscan_time = c.Get("map.keyscan_time", o->keyscan_time);
  o->knn = c.Get("map.knn", o->knn);
  o->max_neighbor_distance = c.Get("map.max_neighbor_distance", o->max_neighbor_distance);
  o->plane_threshold = c.Get("map.plane_threshold", o->plane_threshold);
  o->min_plane_spread = c.Get("map.min_plane_spread", o->min_plane_spread);
}

void LoadSolver(const Config& c, SolverOptions* o) {
  o->max_iterations = c.Get("solver.max_iterations", o->max_iterations);
  o->association_rounds = c.Get("solver.association_rounds", o->association_rounds);
  o->linear_solver = c.Get("solver.linear_solver", o->linear_solver);
  o->threads = c.Get("solver.threads", o->threads);
  o->initial_trust_region_radius = c.Get("solver.initial_trust_region_radius", o->initial_trust_region_radius);
  o->function_tolerance = c.Get("solver.function_tolerance", o->function_tolerance);
  if (!(o->function_tolerance >= 0.0 && o->function_tolerance < 1.0)) {
    throw ConfigError("config " + c.Source() + ": solver.function_tolerance must be in [0, 1)");
  }
}

/// A 4x4 transform of the config as an isometry; its rotation must be orthonormal (1e-3).
Eigen::Isometry3d LoadTransform(const Config& c, const std::string& key) {
  const Eigen::Matrix4d m = c.Require<Eigen::Matrix4d>(key);
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if (!((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-3) || !(R.determinant() > 0.0)) {
    throw ConfigError("config " + c.Source() + ": " + key + ": the rotation part is not a rotation matrix");
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

void LoadTracker(const Config& c, visual::TrackerOptions* o) {
  o->max_features = c.Get("tracker.max_features", o->max_features);
  o->min_distance = c.Get("tracker.min_distance", o->min_distance);
  o->min_new_features = c.Get("tracker.min_new_features", o->min_new_features);
  o->quality = c.Get("tracker.quality", o->quality);
  o->block_size = c.Get("tracker.block_size", o->block_size);
  o->pyramid_levels = c.Get("tracker.pyramid_levels", o->pyramid_levels);
  o->window = c.Get("tracker.window", o->window);
  o->max_fb_error = c.Get("tracker.max_fb_error", o->max_fb_error);
  o->ransac_threshold = c.Get("tracker.ransac_threshold", o->ransac_threshold);
  o->equalize = c.Get("tracker.equalize", o->equalize);
  o->border = c.Get("tracker.border", o->border);
  o->max_gap_s = c.Get("tracker.max_gap_s", o->max_gap_s);
  if (o->max_features < 8 || !(o->min_distance >= 0.0) || o->window < 5 || o->pyramid_levels < 0 ||
      !(o->ransac_threshold > 0.0) || !(o->max_fb_error > 0.0)) {
    throw ConfigError("config " + c.Source() + ": tracker: max_features >= 8, window >= 5, pyramid_levels >= 0, "
                      "min_distance >= 0, ransac_threshold and max_fb_error > 0 are required");
  }
}

CameraOptions LoadCamera(const Config& c) {
  CameraOptions o;
  o.params.model = c.Require<std::string>("camera.model");
  o.params.width = c.Require<int>("camera.width");
  o.params.height = c.Require<int>("camera.height");
  o.params.intrinsics = c.Require<std::vector<double>>("camera.intrinsics");
  std::string error;
  if (!visual::MakeCameraModel(o.params, &error)) throw ConfigError("config " + c.Source() + ": camera: " + error);
  o.T_imu_cam = LoadTransform(c, "camera.T_imu_cam");
  o.time_offset = c.Get("camera.time_offset", o.time_offset);
  o.frontend_thread = c.Get("camera.frontend_thread", o.frontend_thread);
  o.lookahead_s = c.Get("camera.lookahead_s", o.lookahead_s);
  o.time_offset_search_s = c.Get("camera.time_offset_search_s", o.time_offset_search_s);
  if (!(o.time_offset_search_s >= 0.002 && o.time_offset_search_s <= 0.5)) {
    throw ConfigError("config " + c.Source() + ": camera.time_offset_search_s must be in [0.002, 0.5] s");
  }
  if (!(o.lookahead_s >= 0.0 && o.lookahead_s <= 1.0)) {
    throw ConfigError("config " + c.Source() + ": camera.lookahead_s must be in [0, 1] s");
  }
  o.tracker.mask_radius = c.Get("camera.mask_radius", o.tracker.mask_radius);
  LoadTracker(c, &o.tracker);
  o.keyframes.window_size = c.Get("visual.window_size", o.keyframes.window_size);
  o.keyframes.min_parallax_px = c.Get("visual.min_parallax_px", o.keyframes.min_parallax_px);
  o.keyframes.min_tracked = c.Get("visual.min_tracked", o.keyframes.min_tracked);
  o.min_observations = c.Get("visual.min_observations", o.min_observations);
  o.min_triangulation_angle_deg = c.Get("visual.min_triangulation_angle_deg", o.min_triangulation_angle_deg);
  o.max_reprojection_px = c.Get("visual.max_reprojection_px", o.max_reprojection_px);
  o.min_depth = c.Get("visual.min_depth", o.min_depth);
  o.max_depth = c.Get("visual.max_depth", o.max_depth);
  o.sigma_px = c.Get("visual.sigma_px", o.sigma_px);
  o.track_drift_px = c.Get("visual.track_drift_px", o.track_drift_px);
  LoadLoss(c, "visual.loss", &o.loss);
  o.outlier_px = c.Get("visual.outlier_px", o.outlier_px);
  o.marginalize_landmarks = c.Get("visual.marginalize_landmarks", o.marginalize_landmarks);
  o.lidar_depth_sigma = c.Get("visual.lidar_depth_sigma", o.lidar_depth_sigma);
  o.persistent_min_depth = c.Get("visual.persistent_min_depth", o.persistent_min_depth);
  o.max_persistent = c.Get("visual.max_persistent", o.max_persistent);
  if (!(o.persistent_min_depth >= 0.0) || o.max_persistent < 0 || !(o.track_drift_px >= 0.0)) {
    throw ConfigError("config " + c.Source() +
                      ": visual: persistent_min_depth, max_persistent and track_drift_px >= 0 are required");
  }
  if (o.keyframes.window_size < 3 || o.min_observations < 2 || !(o.sigma_px > 0.0) || !(o.min_depth > 0.0) ||
      !(o.max_depth > o.min_depth) || !(o.max_reprojection_px > 0.0) || !(o.outlier_px > 0.0) ||
      !(o.lidar_depth_sigma >= 0.0)) {
    throw ConfigError("config " + c.Source() + ": visual: window_size >= 3, min_observations >= 2, sigma_px, "
                      "max_reprojection_px, outlier_px > 0, lidar_depth_sigma >= 0 and 0 < min_depth < max_depth are required");
  }
  return o;
}

void LoadLoop(const Config& c, loop::LoopOptions* o) {
  o->enable = c.Get("loop.enable", o->enable);
  o->search_radius = c.Get("loop.search_radius", o->search_radius);
  o->min_time_gap_s = c.Get("loop.min_time_gap_s", o->min_time_gap_s);
  o->min_index_gap = c.Get("loop.min_index_gap", o->min_index_gap);
  o->min_interval_s = c.Get("loop.min_interval_s", o->min_interval_s);
  o->submap_half_width = c.Get("loop.submap_half_width", o->submap_half_width);
  o->keyscan_voxel = c.Get("loop.keyscan_voxel", o->keyscan_voxel);
  o->icp_iterations = c.Get("loop.icp_iterations", o->icp_iterations);
  o->icp_max_residual = c.Get("loop.icp_max_residual", o->icp_max_residual);
  o->fitness_threshold = c.Get("loop.fitness_threshold", o->fitness_threshold);
  o->min_inlier_ratio = c.Get("loop.min_inlier_ratio", o->min_inlier_ratio);
  o->min_constraint = c.Get("loop.min_constraint", o->min_constraint);
  o->max_correction_m = c.Get("loop.max_correction_m", o->max_correction_m);
  o->max_correction_rad = c.Get("loop.max_correction_rad", o->max_correction_rad);
  o->max_correction_per_m = c.Get("loop.max_correction_per_m", o->max_correction_per_m);
  o->odometry_sigma_m = c.Get("loop.odometry_sigma_m", o->odometry_sigma_m);
  o->odometry_sigma_rad = c.Get("loop.odometry_sigma_rad", o->odometry_sigma_rad);
  o->loop_sigma_m = c.Get("loop.loop_sigma_m", o->loop_sigma_m);
  o->loop_sigma_rad = c.Get("loop.loop_sigma_rad", o->loop_sigma_rad);
  o->loop_sigma_tilt_rad = c.Get("loop.loop_sigma_tilt_rad", o->loop_sigma_tilt_rad);
  o->async = c.Get("loop.async", o->async);
  // The plane fit of the ICP is the local map's.
  o->knn = c.Get("map.knn", o->knn);
  o->max_neighbor_distance = c.Get("map.max_neighbor_distance", o->max_neighbor_distance);
  o->plane_threshold = c.Get("map.plane_threshold", o->plane_threshold);
  if (!(o->search_radius > 0.0) || !(o->min_time_gap_s >= 0.0) || o->min_index_gap < 1 || !(o->min_interval_s >= 0.0) ||
      o->submap_half_width < 0 || !(o->keyscan_voxel > 0.0) || o->icp_iterations < 1 || !(o->icp_max_residual > 0.0) ||
      !(o->fitness_threshold > 0.0) || !(o->min_inlier_ratio >= 0.0 && o->min_inlier_ratio <= 1.0) || !(o->min_constraint >= 0.0) ||
      !(o->max_correction_m >= 0.0) || !(o->max_correction_rad >= 0.0) || !(o->max_correction_per_m >= 0.0) ||
      !(o->odometry_sigma_m > 0.0) || !(o->odometry_sigma_rad > 0.0) || !(o->loop_sigma_m > 0.0) ||
      !(o->loop_sigma_rad > 0.0) || !(o->loop_sigma_tilt_rad > 0.0)) {
    throw ConfigError("config " + c.Source() +
                      ": loop.search_radius, keyscan_voxel, icp_max_residual, fitness_threshold and the sigmas must be > 0, "
                      "min_index_gap and icp_iterations >= 1, min_inlier_ratio in [0, 1], the others >= 0");
  }
}

void LoadHealth(const Config& c, HealthOptions* o) {
  o->max_velocity = c.Get("health.max_velocity", o->max_velocity);
  o->max_gyro_bias = c.Get("health.max_gyro_bias", o->max_gyro_bias);
  o->max_accel_bias = c.Get("health.max_accel_bias", o->max_accel_bias);
  o->min_association_ratio = c.Get("health.min_association_ratio", o->min_association_ratio);
  o->association_drop = c.Get("health.association_drop", o->association_drop);
  o->min_points = c.Get("health.min_points", o->min_points);
  o->max_bad_association_s = c.Get("health.max_bad_association_s", o->max_bad_association_s);
  o->max_imu_only_s = c.Get("health.max_imu_only_s", o->max_imu_only_s);
  o->max_clock_skew_s = c.Get("health.max_clock_skew_s", o->max_clock_skew_s);
  o->max_imu_gap_s = c.Get("health.max_imu_gap_s", o->max_imu_gap_s);
  o->time_jump_back_s = c.Get("health.time_jump_back_s", o->time_jump_back_s);
  o->seed_max_age_s = c.Get("health.seed_max_age_s", o->seed_max_age_s);
  if (!(o->max_velocity > 0.0) || !(o->max_gyro_bias > 0.0) || !(o->max_accel_bias > 0.0) ||
      !(o->min_association_ratio >= 0.0 && o->min_association_ratio <= 1.0) || o->min_points < 1 ||
      !(o->association_drop >= 0.0 && o->association_drop <= 1.0) ||
      !(o->max_bad_association_s > 0.0) || !(o->max_imu_only_s > 0.0) || !(o->max_clock_skew_s > 0.0) ||
      !(o->max_imu_gap_s > 0.0) || !(o->time_jump_back_s > 0.0) || !(o->seed_max_age_s >= 0.0)) {
    throw ConfigError("config " + c.Source() +
                      ": health.min_association_ratio and association_drop must be in [0, 1], min_points >= 1, seed_max_age_s >= 0 and the "
                      "other health.* values > 0");
  }
}

}  // namespace

EstimatorOptions LoadEstimatorOptions(const Config& c) {
  EstimatorOptions o;
  o.knot_dt = c.Get("estimator.knot_dt", o.knot_dt);
  o.eta = c.Get("estimator.eta", o.eta);
  o.point_sigma = c.Get("estimator.point_sigma", o.point_sigma);
  LoadLoss(c, "estimator.lidar_loss", &o.lidar_loss);
  o.init_velocity_sigma = c.Get("estimator.init_velocity_sigma", o.init_velocity_sigma);
  o.smoothing_lag_s = c.Get("estimator.smoothing_lag_s", o.smoothing_lag_s);
  o.gravity_tilt_sigma = c.Get("estimator.gravity_tilt_sigma", o.gravity_tilt_sigma);
  o.output_rate_hz = c.Get("estimator.output_rate_hz", o.output_rate_hz);
  o.max_points_per_window = c.Get("estimator.max_points_per_window", o.max_points_per_window);
  o.lidar_wait_s = c.Get("estimator.lidar_wait_s", o.lidar_wait_s);
  o.opt_time_offset = c.Get("estimator.opt_time_offset", o.opt_time_offset);
  o.time_offset_delay_s = c.Get("estimator.time_offset_delay_s", o.time_offset_delay_s);
  o.time_offset_max_step_s = c.Get("estimator.time_offset_max_step_s", o.time_offset_max_step_s);
  o.imu_time_offset_walk = c.Get("estimator.imu_time_offset_walk", o.imu_time_offset_walk);
  o.camera_time_offset_walk = c.Get("estimator.camera_time_offset_walk", o.camera_time_offset_walk);
  o.imu_time_offset_settled_walk = c.Get("estimator.imu_time_offset_settled_walk", o.imu_time_offset_settled_walk);
  o.time_offset_rerun = c.Get("estimator.time_offset_rerun", o.time_offset_rerun);
  o.time_offset_rerun_max_s = c.Get("estimator.time_offset_rerun_max_s", o.time_offset_rerun_max_s);
  o.time_offset_rerun_min_change_s = c.Get("estimator.time_offset_rerun_min_change_s", o.time_offset_rerun_min_change_s);
  if (!(o.time_offset_delay_s >= 0.0) || !(o.time_offset_max_step_s > 0.0) || !(o.imu_time_offset_walk >= 0.0) ||
      !(o.camera_time_offset_walk >= 0.0) || !(o.imu_time_offset_settled_walk >= 0.0) || !(o.time_offset_rerun_max_s >= 0.0) ||
      !(o.time_offset_rerun_min_change_s >= 0.0)) {
    throw ConfigError("config " + c.Source() +
                      ": estimator.time_offset_delay_s >= 0, time_offset_max_step_s > 0 and "
                      "imu/camera_time_offset_walk, imu_time_offset_settled_walk, time_offset_rerun_max_s, time_offset_rerun_min_change_s >= 0 are required");
  }
  if (!(o.knot_dt > 0.0) || o.eta < 1 || !(o.point_sigma > 0.0) || !(o.output_rate_hz > 0.0) ||
      !(o.smoothing_lag_s >= 0.0 && o.smoothing_lag_s <= 10.0) || !(o.gravity_tilt_sigma >= 0.0)) {
    throw ConfigError("config " + c.Source() +
                      ": estimator.knot_dt, point_sigma, output_rate_hz must be > 0, eta >= 1, smoothing_lag_s in [0, 10] "
                      "and gravity_tilt_sigma >= 0");
  }
  LoadImu(c, &o.imu);
  LoadInit(c, &o.init, o.imu.gravity);
  LoadFeatures(c, &o.features);
  LoadMap(c, &o.map);
  LoadSolver(c, &o.solver);
  LoadLoop(c, &o.loop);
  LoadHealth(c, &o.health);
  if (o.health.max_imu_only_s <= o.lidar_wait_s) {
    throw ConfigError("config " + c.Source() + ": health.max_imu_only_s must exceed estimator.lidar_wait_s");
  }
  for (size_t i = 0; i < c.Size("lidars"); ++i) {
    LidarSensorOptions l;
    l.T_imu_lidar = LoadTransform(c, "lidars." + std::to_string(i) + ".T_imu_lidar");
    o.lidars.push_back(l);
  }
  if (c.Has("camera")) o.camera = LoadCamera(c);
  return o;
}

SessionOptions LoadSessionOptions(const Config& c, const std::string& out_dir) {
  SessionOptions o;
  o.out_dir = out_dir;
  o.map_voxel = c.Get("output.map_voxel", o.map_voxel);
  o.max_map_points = c.Get("output.max_map_points", o.max_map_points);
  if (!(o.map_voxel > 0.0) || o.max_map_points <= 0) {
    throw ConfigError("config " + c.Source() + ": output.map_voxel and output.max_map_points must be > 0");
  }
  return o;
}

}  // namespace clic::estimator
