#pragma once
/// The continuous-time fixed-lag smoother: LiDAR-inertial (CLIO with one LiDAR, CLIO2 with more;
/// paper Sec. IV, V-A, V-C1) and, with a camera, LiDAR-inertial-camera (CLIC, CLIC2; Sec. V-B).
/// Fed with plain structs in time order; owns the trajectory, the biases, the marginalization
/// prior, the local map and the visual keyframe window.
///
/// Windows: window w covers [T_w, T_w+1), T_w = t0 + w * eta * dt, and is solved once every
/// LiDAR has delivered its points up to T_w+1 and the IMU has passed it. Its active control
/// points are the knots w*eta .. w*eta + eta + 2 (Eq. 26: eta + k - 1 of them). After the solve,
/// the eta oldest of them and the previous window's bias leave: they are marginalized into a
/// prior on the 3 knots the next window shares and on the current bias.
///
/// Camera (visual_update.cpp): each image is tracked when it arrives (the gyro predicts the
/// features' motion; on a thread of its own with camera.frontend_thread); a window takes the
/// frames exposed before its end into the keyframe window, marginalizes the landmarks of a
/// keyframe that leaves it into a prior folded into the next LI prior, triangulates landmarks from
/// the current spline, and adds reprojection factors to the same problem. Only the window's
/// control points move; other knots that visual factors touch are held constant (paper Sec. V-B2).
#include <cmath>
#include <condition_variable>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <ceres/loss_function.h>
#include <ceres/manifold.h>

#include "clic/common/log.h"
#include "clic/common/types.h"
#include "clic/estimator/bias_history.h"
#include "clic/estimator/degeneracy_monitor.h"
#include "clic/estimator/health_monitor.h"
#include "clic/estimator/image_front_end.h"
#include "clic/estimator/imu_buffer.h"
#include "clic/estimator/imu_residual_noise.h"
#include "clic/estimator/lidar_buffer.h"
#include "clic/estimator/loop_closer.h"
#include "clic/estimator/options.h"
#include "clic/estimator/pose_output.h"
#include "clic/estimator/scan_mapper.h"
#include "clic/estimator/time_offset_calibrator.h"
#include "clic/estimator/timing.h"
#include "clic/estimator/visual_back_end.h"
#include "clic/estimator/window_grid.h"
#include "clic/factor/marginalization.h"
#include "clic/loop/loop_closure.h"
#include "clic/spline/fit.h"
#include "clic/visual/feature_tracker.h"
#include "clic/visual/keyframe_window.h"
#include "clic/visual/time_alignment.h"

namespace ceres {
class Problem;
}

namespace clic::estimator {

class Estimator {
 public:
  Estimator(const EstimatorOptions& options, Logger logger);
  ~Estimator();

  /// Measurements, in time order per sensor (older or duplicated ones are dropped and counted).
  void AddImu(const ImuSample& s);
  void AddScan(const LidarScan& scan);
  /// A scan's planar points (lidar::ExtractPlanarScan with options.features), in place of AddScan.
  void AddPlanarScan(lidar::PlanarScan scan);
  /// CLIC: an image (its stamp on the camera clock); ignored without a camera in the options.
  void AddImage(const Image& image);
  /// CLIC with an external front end: the features of an image (stamp on the camera clock, pixels
  /// as measured), in place of AddImage.
  void AddTrackedFrame(const visual::TrackedFrame& frame);
  /// estimator.time_offset_rerun (Session): the tracked frames it takes are kept for
  /// TakeTrackedFrames (off: none are, and those kept are dropped).
  void RecordTrackedFrames(bool on);
  /// The tracked frames taken since the last call (with RecordTrackedFrames), oldest first.
  std::vector<visual::TrackedFrame> TakeTrackedFrames();
  /// Waits until the front end's thread has tracked every image it was given (they are taken).
  void FinishTracking() { AwaitFrames(std::numeric_limits<int64_t>::max()); }
  /// Hands the image tracker over (with its last image and its feature ids) to an estimator that
  /// goes on from here (AdoptTracker): after FinishTracking, its thread stops; no image after.
  std::unique_ptr<visual::FeatureTracker> ReleaseTracker();
  void AdoptTracker(std::unique_ptr<visual::FeatureTracker> tracker) { front_end_->Adopt(std::move(tracker)); }
  /// Solves every window whose data is complete; returns how many were solved.
  int Process();

  /// IMU poses (world frame, z up) at the output rate that will not change any more, oldest
  /// first; each pose is returned once.
  std::vector<spline::TimedPose> TakeFinalPoses();
  /// At the end of the data: also the poses of the last solved window that are not final.
  std::vector<spline::TimedPose> TakeRemainingPoses();

  /// The state at the end of the last solved window (for prediction past it).
  using State = WindowState;
  std::optional<State> LatestState() const;
  /// Divergence (health.*): a window's state beyond physical bounds, its solve failed, the map
  /// alignment lost or the IMU alone for too long. The estimator then solves no more windows and
  /// emits no more poses (those final before the diverged window are still taken); the Session
  /// starts a new one. cause: see Timing::Reset.
  using Divergence = estimator::Divergence;
  const std::optional<Divergence>& Diverged() const { return health_.Diverged(); }
  /// The newest judged window's LiDAR left this direction unconstrained (world frame, unit).
  std::optional<Eigen::Vector3d> DegenerateAxis() const { return degeneracy_.Axis(); }
  /// The state at the end of the last window that passed every health check (nullopt: none yet).
  const std::optional<State>& LastHealthyState() const { return health_.LastHealthy(); }
  /// Starts the trajectory from this state instead of a static initialization (a re-initialization
  /// after a divergence); call before any measurement.
  void Seed(const InitialState& state);
  using NewKeyscan = estimator::NewKeyscan;
  /// The keyscans that entered the local map since the last call.
  std::vector<NewKeyscan> TakeNewKeyscans() { return mapper_.TakeNewKeyscans(); }
  /// The keyscans still waiting for later views go to TakeNewKeyscans (at the end of a run).
  void FlushKeyscans() { mapper_.FlushKeyscans(); }
  /// The most recent scan with final poses, deskewed into the world frame (each point with the
  /// pose at its own time), and its end time.
  const std::vector<Eigen::Vector3d>& LastScanWorld() const { return mapper_.LastScanWorld(); }
  int64_t LastScanEndNs() const { return mapper_.LastScanEndNs(); }

  bool Initialized() const { return trajectory_.has_value(); }
  /// For a run that solved no window: why (the IMU initialization's status, or no LiDAR scan or
  /// image after it). Empty once a window has been solved.
  std::string StartupStatus() const;
  const spline::CubicTrajectory* Trajectory() const { return trajectory_ ? &*trajectory_ : nullptr; }
  const Timing& Timings() const { return timing_; }
  const lidar::LocalMap& Map() const;
  bool HasCamera() const { return camera_ != nullptr; }
  /// The features of the last tracked image (empty without a camera).
  const visual::TrackedFrame& LastTrackedFrame() const;
  /// World positions of the triangulated landmarks of the keyframe window.
  std::vector<Eigen::Vector3d> Landmarks() const;
  /// The current biases (of the last solved window).
  Eigen::Vector3d GyroBias() const;
  Eigen::Vector3d AccelBias() const;
  /// Gravity in the world frame (m/s^2): -z tilted by the estimated tilt.
  Eigen::Vector3d Gravity() const;
  /// IMU samples dropped: not finite, unstamped, saturated, or not newer than the previous one.
  int64_t DroppedImu() const { return imu_.Dropped(); }
  /// The current time offsets t_I and t_C (s; the configured ones until they are estimated).
  double ImuTimeOffset() const { return imu_time_offset_; }
  double CameraTimeOffset() const { return cam_.time_offset; }
  /// estimator.opt_time_offset: t_I moved by less than 0.5 ms over the last second of windows that
  /// estimated it, and t_C (with a camera) has been aligned by rotation and still follows t_I or,
  /// since it stopped, moved by less than that too.
  bool TimeOffsetsSettled() const { return offsets_.Settled(); }
  /// estimator.time_offset_rerun (Session): the configured offsets are what the data up to t_ns
  /// (LiDAR clock) settled on. They are held over it (estimated again from the same data they
  /// would only take the first motion's pull again) and estimated after it; t_C is not aligned
  /// by rotation again.
  void HoldTimeOffsetsUntil(int64_t t_ns) { offsets_.HoldUntil(t_ns); }
  /// Every pose emitted so far, again from the current trajectory (after loop corrections).
  std::vector<spline::TimedPose> CorrectedPoses() const;
  /// loop.enable: every keyscan's time and IMU pose, as corrected by the loops so far (oldest first).
  std::vector<std::pair<int64_t, Eigen::Isometry3d>> KeyscanPoses() const { return loops_.KeyscanPoses(); }
  /// loop.enable: waits for a loop correction in progress and applies it.
  void FinishLoops();
  /// Whether the gravity's tilt is a state (estimator.gravity_tilt_sigma > 0) or held at zero.
  bool EstimatesGravity() const { return o_.gravity_tilt_sigma > 0.0; }

 private:
  using Bias = ImuBias;
  using Frame = ImageFrontEnd::Frame;  ///< a tracked image waiting for its window

  int64_t WindowStart(int64_t w) const { return grid_.WindowStart(w); }
  bool Ready(int64_t w) const;
  /// The trajectory starts at this initial state (static initialization or Seed).
  void StartAt(const InitialState& init);
  /// After a solve: the IMU factors' residuals update the noise of the next window's.
  void UpdateImuNoise(const Window& win);
  /// After a solve: the health checks (HealthMonitor) on what the window tells them.
  void CheckHealth(const Window& win);
  void Solve(int64_t w);
  /// The window's IMU samples and LiDAR points (those taken from the buffers; thinned to
  /// max_points_per_window).
  void CollectMeasurements(Window* win);
  void ExtendAndInitialize(int64_t w, Window* win);
  // Its parts, in the order their factors are added:
  void AddImuFactors(int64_t w, Window* win);  ///< one per sample
  void BridgeImuGap(Window* win);              ///< a weak constant velocity through an IMU gap
  void HoldStill(Window* win);                 ///< zero velocity while standing still
  void AnchorFirstWindow(Window* win);         ///< the initial pose, velocity, biases, tilt (and offsets)
  /// Fig. 5: the new control points alone, from the IMU factors and the velocity it integrates to.
  void InitializeNewKnots(int64_t w, int64_t first_new, size_t num_imu, Window* win);
  void Associate(Window* win) const;
  /// Whether the sensor still stands as in its static initialization (latched off at the first motion).
  bool StillStanding(const Window& win);
  void Optimize(Window* win, int max_iterations);
  /// The window's factors in a Ceres problem, with the time offsets in `held` held constant.
  void BuildProblem(const Window& win, const std::set<const double*>& held, ceres::Problem* problem);
  /// Marginalize's parts: the oldest eta control points, the previous bias, the persistent
  /// landmarks lost in this window ...
  std::vector<double*> BlocksToMarginalize(const Window& win);
  /// ... and, with smoothing, the reprojection factors on those knots in the conditional (their
  /// landmarks, the held knots and the camera's blocks constant).
  void HoldInConditional(const Window& win, const std::set<double*>& knots, factor::Marginalizer* m);
  void Marginalize(Window* win);
  /// The backward pass of the fixed-lag smoother over the conditionals in smoothing_.
  void Smooth();
  /// The scans whose poses are final before final_ns into the world and the local map.
  void UpdateMap(int64_t final_ns);
  // visual_update.cpp
  /// Whether an image stamp is newer than the last one (logs and counts the drop otherwise).
  bool NewerImage(int64_t t_ns);
  void DropImage(const std::string& key, const std::string& error);
  /// Takes the features of an accepted image into the frames waiting for their window.
  void AddFrame(visual::TrackedFrame tracked);
  /// Adds the frames the thread has tracked; waits until every queued image exposed before
  /// end_ns is among them (end_ns = min: no waiting).
  void AwaitFrames(int64_t end_ns);
  std::optional<Eigen::Quaterniond> GyroRotation(int64_t from_ns, int64_t to_ns) const;
  int64_t ImageTime(int64_t stamp_ns) const;
  /// Before the first window that estimates t_C: the coarse alignment by rotation
  /// (visual::AlignCameraTime), which moves t_C there if it finds a clear minimum. What it finds
  /// is t_C relative to t_I: until t_I has settled, t_C follows it (held in the solves).
  void AlignCameraTimeOffset(Window* win);
  /// An IMU sample's time on the LiDAR's clock (its stamp + t_I).
  int64_t ImuTime(int64_t stamp_ns) const { return stamp_ns + SecToNs(imu_time_offset_); }
  /// The information the window's IMU factors hold on t_I at its initial state (s^-2: sum of the
  /// whitened residuals' squared derivatives). Standing still, or turning at a constant rate, it
  /// is ~0: the offsets are held in such a window instead of wandering with the prior's walk.
  double TimeOffsetInformation(const Window& win) const;
  Bias& BiasOf(int64_t w) { return biases_.Of(w); }

  EstimatorOptions o_;
  Logger log_;
  ImuInitializer initializer_;
  ImuResidualNoise imu_noise_;  ///< the IMU factors' noise (imu.adaptive_noise)
  std::optional<InitialState> init_;
  bool still_ = true;  ///< no motion since the static initialization (init.motion_sigmas)
  std::optional<spline::CubicTrajectory> trajectory_;
  WindowGrid grid_;  ///< the knots' and windows' times
  double InvKnotDt() const { return grid_.InvKnotDt(); }  ///< 1 / knot spacing (1/s)
  int64_t next_window_ = 0;
  ImuBuffer imu_;  ///< the accepted IMU samples until their window
  LidarBuffer lidar_;  ///< the LiDARs' points until their window
  BiasHistory biases_;  ///< each window's IMU bias
  std::unique_ptr<factor::PriorFactor> prior_;
  /// The conditionals of the last marginalizations within the smoothing lag, oldest first, and
  /// which of their marginalized blocks are control points (written back; biases are not).
  struct Smoothing {
    factor::Conditional conditional;
    std::vector<bool> write;
  };
  std::deque<Smoothing> smoothing_;
  int SmoothingWindows() const;
  /// A LiDAR's extrinsic as (constant) parameter blocks.
  struct LidarExtrinsic {
    Eigen::Quaterniond q;
    Eigen::Vector3d t;
  };
  std::vector<LidarExtrinsic> extrinsics_;  ///< per LiDAR
  double imu_time_offset_ = 0.0;
  /// Tilt of the gravity from the world's -z (rad, about x and y; see factor::TiltedGravity).
  Eigen::Vector2d gravity_tilt_ = Eigen::Vector2d::Zero();
  ScanMapper mapper_;  ///< the scans with final poses into the local map
  PoseOutput output_;  ///< the final poses at the output rate
  Timing timing_;
  HealthMonitor health_;
  DegeneracyMonitor degeneracy_;  ///< the spans where the LiDAR leaves a direction unconstrained
  TimeOffsetCalibrator offsets_;  ///< when t_I and t_C are states, their settling, t_C's alignment
  bool have_extero_ = false;        ///< a LiDAR scan or an image has been accepted
  // camera
  std::shared_ptr<const visual::CameraModel> camera_;
  std::unique_ptr<ImageFrontEnd> front_end_;  ///< with a camera
  CameraCalibration cam_;                ///< the camera's blocks: q_IC, t_IC, t_C
  std::unique_ptr<VisualBackEnd> visual_;  ///< with a camera: keyframes, landmarks, their factors
  // Loop closure (loop.enable; loop_update.cpp).
  LoopCloser loops_;
  /// After each window: applies a finished correction, or starts the verification of a candidate.
  void UpdateLoop(int64_t now_ns);
  void ApplyLoop(const loop::LoopCorrection& c, int64_t now_ns);
};

}  // namespace clic::estimator
