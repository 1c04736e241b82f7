#include "clic/estimator/options_io.h"

namespace clic::estimator {
namespace {

void LoadImu(const Config& c, ImuOptions* o) {
  o->gyro_noise = c.Require<double>("imu.gyro_noise");
  o->accel_noise = c.Require<double>("imu.accel_noise");
  o->gyro_walk = c.Require<double>("imu.gyro_walk");
  o->accel_walk = c.Require<double>("imu.accel_walk");
  o->rate_hz = c.Require<double>("imu.rate_hz");
  o->gravity = c.Get("imu.gravity", o->gravity);
}

void LoadInit(const Config& c, InitializerOptions* o, double gravity) {
  o->window_s = c.Get("init.window_s", o->window_s);
  o->max_gyro_std = c.Get("init.max_gyro_std", o->max_gyro_std);
  o->max_accel_std = c.Get("init.max_accel_std", o->max_accel_std);
  o->max_gravity_error = c.Get("init.max_gravity_error", o->max_gravity_error);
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
}

void LoadSolver(const Config& c, SolverOptions* o) {
  o->max_iterations = c.Get("solver.max_iterations", o->max_iterations);
  o->association_rounds = c.Get("solver.association_rounds", o->association_rounds);
  o->linear_solver = c.Get("solver.linear_solver", o->linear_solver);
  o->threads = c.Get("solver.threads", o->threads);
  o->initial_trust_region_radius = c.Get("solver.initial_trust_region_radius", o->initial_trust_region_radius);
}

}  // namespace

EstimatorOptions LoadEstimatorOptions(const Config& c) {
  EstimatorOptions o;
  o.knot_dt = c.Get("estimator.knot_dt", o.knot_dt);
  o.eta = c.Get("estimator.eta", o.eta);
  o.point_sigma = c.Get("estimator.point_sigma", o.point_sigma);
  o.lidar_loss.type = c.Get("estimator.lidar_loss.type", o.lidar_loss.type);
  o.lidar_loss.scale = c.Get("estimator.lidar_loss.scale", o.lidar_loss.scale);
  o.init_velocity_sigma = c.Get("estimator.init_velocity_sigma", o.init_velocity_sigma);
  o.output_rate_hz = c.Get("estimator.output_rate_hz", o.output_rate_hz);
  o.max_points_per_window = c.Get("estimator.max_points_per_window", o.max_points_per_window);
  o.lidar_wait_s = c.Get("estimator.lidar_wait_s", o.lidar_wait_s);
  if (!(o.knot_dt > 0.0) || o.eta < 1 || !(o.point_sigma > 0.0) || !(o.output_rate_hz > 0.0)) {
    throw ConfigError("config " + c.Source() + ": estimator.knot_dt, point_sigma, output_rate_hz must be > 0 and eta >= 1");
  }
  LoadImu(c, &o.imu);
  LoadInit(c, &o.init, o.imu.gravity);
  LoadFeatures(c, &o.features);
  LoadMap(c, &o.map);
  LoadSolver(c, &o.solver);
  for (size_t i = 0; i < c.Size("lidars"); ++i) {
    LidarSensorOptions l;
    l.T_imu_lidar.matrix() = c.Require<Eigen::Matrix4d>("lidars." + std::to_string(i) + ".T_imu_lidar");
    o.lidars.push_back(l);
  }
  std::string error;
  ceres::LossFunction* loss = nullptr;
  if (!factor::MakeLoss(o.lidar_loss, &loss, &error)) throw ConfigError("config " + c.Source() + ": estimator.lidar_loss: " + error);
  delete loss;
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
