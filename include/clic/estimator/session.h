#pragma once
/// One run of the estimator with its outputs: the object both clic_offline and clic_node drive
/// (one code path). It feeds the estimator, writes trajectory.tum as windows become final,
/// accumulates the global map, predicts the IMU pose past the last solved window at the IMU rate,
/// and writes timing.json, config_used.yaml and map.pcd at the end.
#include <deque>
#include <optional>
#include <string>

#include "clic/estimator/estimator.h"
#include "clic/estimator/output_files.h"
#include "clic/lidar/global_map.h"

namespace clic::estimator {

struct SessionOptions {
  /// Output folder (created): trajectory.tum, timing.json, config_used.yaml, map.pcd.
  std::string out_dir;
  /// Global map: voxel edge (m) and size cap (points).
  double map_voxel = 0.2;
  int64_t max_map_points = 5000000;
};

class Session {
 public:
  /// Throws std::runtime_error if the output folder cannot be created or written.
  Session(const EstimatorOptions& options, const SessionOptions& session, const std::string& effective_config,
          Logger logger);
  ~Session();

  void AddImu(const ImuSample& s);
  void AddScan(const LidarScan& scan);
  /// CLIC: an image (dropped without a camera in the config).
  void AddImage(const Image& image);
  /// Solves the windows that are ready and writes their final poses; returns how many.
  int Process();

  /// The IMU state predicted at the newest IMU sample, from the last solved window (spline) and
  /// the IMU integrated past it; nullopt before the first window.
  const std::optional<Estimator::State>& Predicted() const { return predicted_; }
  const Estimator& Core() const { return estimator_; }
  const lidar::GlobalMap& GlobalMap() const { return global_map_; }
  /// First to last measurement time (s).
  double DataSeconds() const;
  size_t PosesWritten() const { return writer_.Count(); }
  /// The final poses written by the last Process() that solved a window.
  const std::vector<spline::TimedPose>& LastFinalPoses() const { return last_final_; }

  /// Writes the global map (PCD); returns false if the file cannot be written.
  bool SaveMap(const std::string& path) const;
  /// Flushes the last poses and writes timing.json (total = processing_s), config_used.yaml and
  /// map.pcd. Idempotent.
  void Finish(double processing_s);

 private:
  void Repredict();

  SessionOptions o_;
  Logger log_;
  std::string config_yaml_;
  Estimator estimator_;
  TrajectoryWriter writer_;
  lidar::GlobalMap global_map_;
  std::deque<ImuSample> recent_imu_;  ///< samples past the last solved window
  std::optional<Estimator::State> predicted_;
  std::vector<spline::TimedPose> last_final_;
  int64_t first_ns_ = -1, last_ns_ = -1;
  bool finished_ = false;
};

}  // namespace clic::estimator
