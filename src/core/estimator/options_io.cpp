#include "clic/estimator/options_io.h"

#include "clic/common/options_loader.h"

namespace clic::estimator {
namespace {

void Check(bool ok, const Config& c, const std::string& what) {
  if (!ok) throw ConfigError("config " + c.Source() + ": " + what);
}

/// The camera, its tracker and the visual back end (sections camera, tracker, visual).
CameraOptions LoadCamera(const Config& c) {
  CameraOptions o;
  LoadOptions(c, "camera", &o);
  std::string error;
  Check(visual::MakeCameraModel(o.Params(), &error) != nullptr, c, "camera: " + error);
  LoadOptions(c, "tracker", &o.tracker);
  o.tracker.mask_radius = o.mask_radius;
  LoadOptions(c, "visual", &o.keyframes);
  LoadOptions(c, "visual", &o.visual);
  Check(o.visual.max_depth > o.visual.min_depth, c, "visual.max_depth must exceed visual.min_depth");
  return o;
}

}  // namespace

EstimatorOptions LoadEstimatorOptions(const Config& c) {
  EstimatorOptions o;
  LoadOptions(c, "estimator", &o);
  LoadOptions(c, "imu", &o.imu);
  LoadOptions(c, "init", &o.init);
  o.init.gravity = o.imu.gravity;
  LoadOptions(c, "features", &o.features);
  Check(o.features.min_range <= o.features.max_range, c, "features.min_range must not exceed features.max_range");
  LoadOptions(c, "map", &o.map);
  LoadOptions(c, "solver", &o.solver);
  LoadOptions(c, "loop", &o.loop);
  // The plane fit of the loop's ICP is the local map's.
  o.loop.knn = o.map.knn;
  o.loop.max_neighbor_distance = o.map.max_neighbor_distance;
  o.loop.plane_threshold = o.map.plane_threshold;
  LoadOptions(c, "health", &o.health);
  Check(o.health.max_imu_only_s > o.lidar_wait_s, c, "health.max_imu_only_s must exceed estimator.lidar_wait_s");
  for (size_t i = 0; i < c.Size("lidars"); ++i) {
    LidarSensorOptions l;
    LoadOptions(c, "lidars." + std::to_string(i), &l);
    o.lidars.push_back(l);
  }
  if (c.Has("camera")) o.camera = LoadCamera(c);
  return o;
}

SessionOptions LoadSessionOptions(const Config& c, const std::string& out_dir) {
  SessionOptions o;
  LoadOptions(c, "output", &o);
  o.out_dir = out_dir;
  return o;
}

}  // namespace clic::estimator
