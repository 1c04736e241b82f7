#pragma once
/// One run of the estimator with its outputs: the object both clic_offline and clic_node drive
/// (one code path). It feeds the estimator, writes trajectory.tum as windows become final,
/// accumulates the global map, predicts the IMU pose past the last solved window at the IMU rate,
/// and writes timing.json, config_used.yaml and map.pcd at the end.
///
/// With the online temporal calibration (estimator.time_offset_rerun) it keeps what the estimator
/// took until the offsets settle, then starts a second run from the first message with them; it
/// catches up beside the first (all at once, or a slice of wall time per Process() while the first
/// goes on) and replaces it, trajectory.tum and the global map included, once it has every
/// message. What is kept does not depend on the offsets: the IMU samples, the scans' planar points
/// (not the scans) and the images' tracked features (not the images; the tracker goes without the
/// gyro's prediction until the offsets are aligned, and is handed over to the second run). The
/// second run holds the settled offsets over the data the first settled on, and estimates them
/// after it (Estimator::HoldTimeOffsetsUntil).
///
/// Resets (health.*): when the estimator diverges, the run starts over with a new estimator, from
/// the last healthy state propagated with the IMU; trajectory.tum gets a "# reset ..." line and
/// goes on. If that state is too old, from a static initialization: a new world frame, so a new
/// segment as below. When a sensor's time goes back by more
/// than health.time_jump_back_s (a looping bag), the run starts over from a static
/// initialization in a new segment: trajectory_2.tum and map_2.pcd (then _3, ...); the other
/// sensors' messages from before the jump are dropped until their time goes back too.
#include <chrono>
#include <deque>
#include <map>
#include <set>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "clic/estimator/estimator.h"
#include "clic/estimator/odometry_predictor.h"
#include "clic/estimator/sensor_clocks.h"
#include "clic/estimator/output_files.h"
#include "clic/lidar/global_map.h"

namespace clic::estimator {

/// Config section output.
#define CLIC_OUTPUT_OPTIONS(X)                                                                         \
  X(opt, double, map_voxel, 0.2, "m", x > 0, "map.pcd: one point per voxel of this edge")           \
  X(opt, int64_t, max_map_points, 5000000, "points", x > 0, "map.pcd: at most this many points")

struct SessionOptions {
  CLIC_OUTPUT_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_OUTPUT_OPTIONS)
  /// Output folder (created): trajectory.tum, timing.json, config_used.yaml, map.pcd.
  std::string out_dir;
  /// Wall time (s) a second run (estimator.time_offset_rerun) catches up for per Process(); 0: all
  /// at once (offline). The live node takes a slice, so that the messages keep flowing and the
  /// first run keeps publishing until the second has caught up.
  double rerun_slice_s = 0.0;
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
  /// What one Process() did: all the node and the offline runner need to publish and report.
  struct Update {
    /// Windows solved (a second run that has just replaced the first counts as one).
    int windows = 0;
    /// The poses that became final and were written to trajectory.tum (after a restart: all of
    /// the second run's so far).
    std::vector<spline::TimedPose> final_poses;
    /// With windows: the state at the newest solved window's end and its angular velocity (rad/s,
    /// IMU frame; bias-free, from the spline).
    std::optional<Estimator::State> newest;
    Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
    /// With windows: the newest judged window's LiDAR was degenerate along this direction (world
    /// frame, unit; DegeneracyMonitor).
    std::optional<Eigen::Vector3d> degenerate_axis;
    bool restarted = false;        ///< a second run (estimator.time_offset_rerun) replaced the first
    /// Since the last Process() (time going back starts over when the message comes):
    bool reset = false;            ///< the run started over (health.*, time going back): Resets()
    bool new_segment = false;      ///< ... in a new world frame: Segment() went up
    bool loop_applied = false;     ///< a loop correction moved the past: CorrectedPoses(), Loops()
    bool offsets_settled = false;  ///< estimator.opt_time_offset: the offsets settled (once per session)
  };
  /// Solves the windows that are ready and writes their final poses.
  Update Process();

  /// The IMU state predicted at the newest IMU sample's time on the estimator's clock (its stamp
  /// plus t_I), from the last solved window (spline) and the IMU integrated past it; nullopt
  /// before the first window.
  const std::optional<Estimator::State>& Predicted() const { return predictor_.Predicted(); }
  /// The stamp (IMU clock) of the sample Predicted() is at; -1 if it is not at a sample.
  int64_t PredictedStamp() const { return predictor_.PredictedStamp(); }
  /// The current run's estimator (tests; the node and the offline runner use what follows).
  const Estimator& Core() const { return *run_.estimator; }
  // What the node draws, of the current run (Estimator's accessors of the same names).
  bool Initialized() const { return run_.estimator->Initialized(); }
  bool HasCamera() const { return run_.estimator->HasCamera(); }
  /// Why there is no trajectory yet (empty once there is).
  std::string StartupStatus() const { return run_.estimator->StartupStatus(); }
  const visual::TrackedFrame& LastTrackedFrame() const { return run_.estimator->LastTrackedFrame(); }
  const std::vector<Eigen::Vector3d>& LastScanWorld() const { return run_.estimator->LastScanWorld(); }
  int64_t LastScanEndNs() const { return run_.estimator->LastScanEndNs(); }
  std::vector<Eigen::Vector3d> Landmarks() const { return run_.estimator->Landmarks(); }
  std::vector<Eigen::Vector3f> LocalMapPoints() const { return run_.estimator->Map().Points(); }
  std::vector<spline::TimedPose> CorrectedPoses() const { return run_.estimator->CorrectedPoses(); }
  const std::vector<Timing::Loop>& Loops() const { return run_.estimator->Timings().loops; }
  /// How many times a second run replaced the first (0 or 1): trajectory.tum, Update::final_poses and
  /// the global map are then the second's.
  int Restarts() const { return restarts_; }
  /// Every time the run started over (divergence, time going back), oldest first.
  const std::vector<Timing::Reset>& Resets() const { return resets_; }
  /// The current segment (1 until time went back; then trajectory_<n>.tum, map_<n>.pcd).
  int Segment() const { return segment_; }
  const lidar::GlobalMap& GlobalMap() const { return run_.map; }
  /// First to last measurement time (s).
  double DataSeconds() const;
  size_t PosesWritten() const { return run_.writer->Count(); }

  /// Writes the global map (PCD; after loop corrections, rebuilt at the corrected keyscan poses
  /// first); returns false if the file cannot be written.
  bool SaveMap(const std::string& path);
  /// Lets a second run catch up, flushes the last poses and writes timing.json (total =
  /// processing_s), config_used.yaml and map.pcd. Idempotent.
  void Finish(double processing_s);

 private:
  /// An image kept for the second run: until the first run's tracker has tracked it (or dropped
  /// it), the image; then its features alone.
  struct CameraSlot {
    int64_t t_ns = 0;
    std::optional<Image> image;
    std::optional<visual::TrackedFrame> frame;
    bool dropped = false;
  };
  using Message = std::variant<ImuSample, lidar::PlanarScan, Image, std::shared_ptr<CameraSlot>>;
  /// An estimator with its trajectory file and global map.
  struct Run {
    std::unique_ptr<Estimator> estimator;
    std::unique_ptr<TrajectoryWriter> writer;
    lidar::GlobalMap map;
    size_t map_loops = 0;  ///< the estimator's loops the map has been corrected for
  };
  /// The second run, catching up with the messages.
  struct Rerun {
    Run run;
    std::deque<Message> queue;  ///< messages it has yet to take
    std::vector<spline::TimedPose> poses;  ///< its final poses so far
    std::chrono::steady_clock::time_point started;
    double busy_s = 0.0;
  };

  void Feed(Estimator* estimator, const Message& m);
  /// Fills the kept images' slots with the frames the first run's tracker has made since.
  void CollectFrames();
  /// Solves the ready windows of a run, writes its final poses and adds its keyscans to its map.
  int Solve(Run* run, std::vector<spline::TimedPose>* final_poses);
  /// The prediction again from the estimator's newest state.
  void Repredict();
  /// A global map (keeping its keyscans for CorrectMap with loop.enable).
  lidar::GlobalMap NewMap() const;
  /// Takes the run's new keyscans into its global map.
  void AddKeyscans(Run* run);
  /// After new loop corrections: moves the map's keyscans to their corrected poses.
  void CorrectMap(Run* run);
  /// estimator.time_offset_rerun: after each message, keeps it (or stops keeping past the limit).
  void Keep(const Message& m);
  /// Drops what was kept, and the first run records no more frames.
  void StopKeeping();
  /// Once the offsets have settled: starts the second run (or stops keeping if they hardly moved).
  void MaybeStartRerun();
  /// Feeds the second run for up to budget_s of wall time (< 0: until it has every message);
  /// true once it has replaced the first (then *poses: all of the second run's final poses).
  bool CatchUp(double budget_s, std::vector<spline::TimedPose>* poses = nullptr);
  /// The first run's record of the offsets up to the switch, the second's after it; with the
  /// counts and stage times of the runs that ended in a reset.
  Timing MergedTimings() const;
  /// The current run's (with the first run's, estimator.time_offset_rerun).
  Timing RunTimings() const;
  /// Whether a message of this sensor ("imu", "lidar0", "camera") is used: a time jump back
  /// starts the run over (StartOver); a sensor's messages from before another's jump are dropped.
  bool CheckTime(const std::string& sensor, int64_t t_ns);
  /// The run starts over: a new estimator (seeded from the last healthy state after a
  /// divergence), a "# reset" line; new trajectory/map files when time went back (time_jump) or
  /// the new estimator is not seeded (a static initialization is a new world frame).
  void StartOver(const std::string& cause, const std::string& what, int64_t t_ns, bool time_jump);
  /// The output file of the current segment: name, or name_<n>.ext.
  std::string SegmentPath(const std::string& name) const;

  SessionOptions o_;
  Logger log_;
  std::string config_yaml_;
  EstimatorOptions options_;
  Run run_;  ///< the run whose estimates are published
  OdometryPredictor predictor_;  ///< the odometry past the last solved window
  int64_t first_ns_ = -1, last_ns_ = -1;
  bool finished_ = false;
  bool keeping_ = false;  ///< the messages are kept for a second run
  std::vector<Message> kept_;
  std::deque<std::shared_ptr<CameraSlot>> pending_slots_;  ///< kept images not tracked yet, oldest first
  std::optional<Rerun> rerun_;
  int restarts_ = 0;
  std::optional<Timing> first_run_;  ///< the first run's timing, up to the switch
  /// What the Updates have reported so far.
  struct Reported {
    size_t resets = 0;             ///< resets_.size() at the end of the last Process()
    int segment = 1;               ///< segment_ likewise
    bool offsets_settled = false;  ///< Update::offsets_settled (once per session)
  };
  Reported reported_;
  double settled_data_s_ = 0.0;      ///< the data time (s from the first message) the offsets settled at
  // Resets.
  std::deque<ImuSample> imu_history_;  ///< the last seconds of IMU samples (to propagate a seed)
  SensorClocks clocks_;  ///< each sensor's newest stamp, its time going back
  std::vector<Timing::Reset> resets_;
  std::vector<Timing> ended_;    ///< the timings of the runs that ended in a reset
  int segment_ = 1;
  mutable int maps_made_ = 0;  ///< names each map's spill file
  double data_s_before_ = 0.0;   ///< data seconds of the segments before this one
};

}  // namespace clic::estimator
